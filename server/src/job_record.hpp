#pragma once
// One job as the service keeps it: the row of the jobs table and what GET /v1/jobs/{id} shows.
#include <cstdint>
#include <optional>
#include <string>

namespace recoat::server {

// queued -> running -> succeeded | failed | cancelled; queued -> cancelled; running -> queued
// only when the server stops or restarts during the run (see JobService).
enum class JobState { queued, running, succeeded, failed, cancelled };
const char* to_string(JobState s);
std::optional<JobState> parse_job_state(const std::string& s);
inline bool is_finished(JobState s) {
  return s == JobState::succeeded || s == JobState::failed || s == JobState::cancelled;
}

struct JobRecord {
  std::int64_t seq = 0;  // insertion order: the queue order and the list's page token
  std::string id;        // 16 lowercase hex digits
  JobState state = JobState::queued;
  std::string kind, name;
  std::string spec;       // the submitted document, verbatim
  std::string spec_hash;  // SHA-256 of the canonical (sorted, compact) spec JSON
  std::string idempotency_key;  // empty: none
  std::string created, started, finished;  // ISO 8601 UTC, empty when not yet
  double progress = 0.0;  // 0..1
  std::string stage;
  std::string error;      // why it failed
  int attempts = 0;       // runs started (a restart during a run re-queues it)
  std::int64_t particles = 0;
  std::string files;      // JSON manifest [{name, size, sha256}] once succeeded
  std::string metrics;    // JSON metrics document once succeeded
  std::string summary;    // human-readable result lines
  double wall_time = 0.0;  // [s] of the successful run
  std::string executor_ref;  // where the current run lives outside this process ("slurm:1234"); empty: local
};

}  // namespace recoat::server
