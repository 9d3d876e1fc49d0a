#pragma once
// The jobs table in SQLite (WAL mode, synchronous FULL): every state change is committed before
// it is acted on, so a crash loses no accepted job and no finished result. Thread-safe: writes
// go through one connection behind a mutex (a few small writes per job); get() and list() borrow
// one of a few read-only connections, so a status request never waits for a writer's fsync
// (WAL readers see the last commit without locking).
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "job_record.hpp"

struct sqlite3;

namespace recoat::server {

class JobStore {
 public:
  explicit JobStore(const std::filesystem::path& file);  // creates or opens; throws std::runtime_error
  ~JobStore();
  JobStore(const JobStore&) = delete;
  JobStore& operator=(const JobStore&) = delete;

  // Inserts `job` (seq assigned) unless a job with its idempotency key exists: then returns that.
  // The check and the insert are one transaction.
  std::optional<JobRecord> insert_unless_key_exists(JobRecord& job);
  std::optional<JobRecord> find_by_key(const std::string& idempotency_key);
  void save(const JobRecord& job);  // every mutable column of an existing row
  void save_progress(const std::string& id, double progress, const std::string& stage);
  bool remove(const std::string& id);
  std::optional<JobRecord> get(const std::string& id);
  // Up to `limit` jobs with seq > after_seq in seq order, of one state or all.
  std::vector<JobRecord> list(std::optional<JobState> state, std::int64_t after_seq, int limit);
  std::size_t count(JobState state);

 private:
  void exec(const char* sql);
  class Reader;  // a borrowed read-only connection, returned to the pool when it goes
  std::filesystem::path file_;
  std::mutex mutex_;
  sqlite3* db_ = nullptr;
  std::mutex readers_mutex_;
  std::vector<sqlite3*> idle_readers_;
};

}  // namespace recoat::server
