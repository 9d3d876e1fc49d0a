#pragma once
// The queue and the worker pool, knowing nothing of HTTP: jobs are validated and admitted
// (limits, queue length, idempotency), recorded in the JobStore, handed by `workers` threads to
// the executor (executor.hpp: the local engine with `job_threads` threads, or Slurm), and their
// results written to data_dir/jobs/ID/ through data_dir/jobs/ID.partial/ (renamed when complete). Recoating jobs share the settled-bed
// cache data_dir/settled-beds/ (pipeline settled_bed_folder.hpp): a sweep over blade speed,
// dose or layer thickness settles its reservoir once.
//
// Restart policy: on start, jobs found `running` (the previous server died or stopped during
// the run) go back to the queue at their old place; one that has already been started
// `max_attempts` times is failed with that reason instead, so a spec that crashes the server
// cannot crash it forever. A graceful stop (SIGINT/SIGTERM) interrupts running jobs the same way.
// Jobs an executor runs outside this process (Slurm) are not interrupted: they keep running,
// and the next start re-attaches them by their executor reference (attempts unchanged); one the
// executor no longer knows and that left no result is re-queued under the same max_attempts rule.
// A re-queued recoating job continues from its checkpoint (DATA/jobs/ID.checkpoint, written
// every checkpoint_seconds and on a graceful stop), bit for bit the run it would have been.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "executor.hpp"
#include "job_store.hpp"
#include "recoat/errors.hpp"
#include "recoat/settled_bed_folder.hpp"

namespace recoat::server {

struct ServiceConfig {
  std::filesystem::path data_dir = "recoat-data";
  int workers = 1;
  int job_threads = 0;  // engine threads per job; 0: the machine's cores divided by workers
  std::size_t max_queue = 64;        // queued jobs; more submissions are refused (retry later)
  std::size_t max_particles = 100000;
  double max_simulated_time = 5.0;   // [s] upper bound of a job's simulated time
  // Planned work, particles x the bound of the steps at the time step the run will use: 1e11 is
  // five paper-scale runs at 4 gamma_0 (2.0e10 each), about 2 h on 2 cores.
  double max_particle_steps = 1e11;
  double max_run_seconds = 21600;    // [s] wall clock of one run before it is failed
  // [s] of wall clock between a running recoating job's checkpoints (DATA/jobs/ID.checkpoint;
  // also kept when the server stops it): a job re-queued by a restart continues from its
  // checkpoint instead of starting over. 0: none.
  double checkpoint_seconds = 600;
  int max_attempts = 3;
  std::uintmax_t settled_beds_max_bytes = SettledBedFolder::kDefaultMaxBytes;  // DATA/settled-beds/
};

// Why a submission or request was refused; the HTTP layer maps `kind` to a status.
struct ServiceError : std::runtime_error {
  enum Kind { bad_request, invalid_spec, conflict, queue_full, not_found, not_ready };
  ServiceError(Kind k, std::string title_text, const std::string& detail, std::vector<FieldError> field_errors = {})
      : std::runtime_error(detail), kind(k), title(std::move(title_text)), fields(std::move(field_errors)) {}
  Kind kind;
  std::string title;
  std::vector<FieldError> fields;
};

struct JobPage {
  std::vector<JobRecord> jobs;
  std::string next_page_token;  // empty: the last page
};

class JobService {
 public:
  // Opens the store, recovers, starts the workers. No executor: a LocalExecutor from `config`.
  explicit JobService(ServiceConfig config, std::unique_ptr<Executor> executor = nullptr);
  ~JobService();                              // stop()
  JobService(const JobService&) = delete;
  JobService& operator=(const JobService&) = delete;

  struct Submitted {
    JobRecord job;
    bool created;  // false: an earlier submission with the same idempotency key and body
  };
  Submitted submit(const std::string& body, const std::string& idempotency_key);
  std::optional<JobRecord> get(const std::string& id);  // with live progress while running
  JobPage list(const std::string& state, const std::string& limit, const std::string& page_token);

  // DELETE: a queued job is cancelled at once, a running one is asked to stop (it turns
  // `cancelled` within one progress interval), a finished one is deleted with its files.
  enum class Removal { cancelled, cancel_requested, deleted };
  Removal cancel_or_delete(const std::string& id);

  // The folder of a succeeded job's files, and the names its manifest lists.
  std::filesystem::path job_folder(const std::string& id) const;

  struct Counts {
    std::size_t queued = 0, running = 0;
  };
  Counts counts();
  const ServiceConfig& config() const { return config_; }
  const char* executor_name() const { return executor_->name(); }

  // Stops taking work, interrupts running jobs (back to `queued`), joins the workers.
  void stop();

 private:
  struct Running {
    std::atomic<bool> cancel{false};
    std::atomic<bool> interrupted{false};  // by stop(): re-queue rather than cancel
    bool requeue = false;  // the run was lost: queue the job again once this worker lets go of it
    std::mutex mutex;
    double progress = 0.0;
    std::string stage;
  };
  void recover();
  void worker_loop();
  void run_job(JobRecord job, bool reattach);
  bool requeue(JobRecord& job, const std::string& why);
  void transition(JobRecord& job, JobState to, const std::string& why = "");
  std::string new_id();

  ServiceConfig config_;
  JobStore store_;
  std::mutex mutex_;  // queue_, running_, stopping_, submissions
  std::condition_variable wake_;
  std::unique_ptr<Executor> executor_;
  std::deque<std::string> queue_;
  std::set<std::string> reattach_;  // queued ids whose run goes on in the executor: follow, not start
  std::set<std::string> cancel_on_pickup_;  // re-attached ids DELETEd before a worker took them
  std::map<std::string, std::shared_ptr<Running>> running_;
  bool stopping_ = false;
  std::vector<std::thread> workers_;
};

}  // namespace recoat::server
