#pragma once
// The seam between the service and whatever runs a job. The service keeps admission, the job
// store, recovery and the result folders; an executor only starts a run, follows it and cancels
// it. Two executors: LocalExecutor (the engine on this process's worker threads, the default)
// and SlurmExecutor (each job a batch job of `recoat run` on a Slurm cluster).
//
// A run writes its files into `partial` (DATA/jobs/ID.partial/); on `succeeded` the service
// computes the manifest and renames the folder, whichever executor ran it.
#include <filesystem>
#include <functional>
#include <string>

#include "job_record.hpp"

namespace recoat::server {

// Where a job's run keeps its checkpoint: DATA/jobs/ID.checkpoint, beside its partial folder
// (which a re-run starts afresh). The service removes it once the job has ended.
inline std::filesystem::path checkpoint_of(const std::filesystem::path& partial) {
  return std::filesystem::path(partial).replace_extension(".checkpoint");
}

struct RunHooks {
  // The executor handed the run to another system under this reference ("slurm:1234"); the
  // service records it (and counts the attempt) before the run can start.
  std::function<void(const std::string& executor_ref)> submitted;
  std::function<void()> started;  // the run is executing now (not waiting for resources)
  std::function<void(double overall, const std::string& stage)> progress;
  // False: stop the run. `interrupted()` tells whether the server is stopping (an executor whose
  // runs outlive the server leaves them running then) rather than the user cancelling.
  std::function<bool()> keep_going;
  std::function<bool()> interrupted;
};

struct RunEnd {
  enum Kind {
    succeeded,  // the result files are in `partial`; metrics, summary and wall_time are set
    failed,     // `error` says why, in words for the user
    stopped,    // ended because keep_going() turned false; nothing left in `partial`
    detached,   // the server is stopping and the run goes on elsewhere: re-attach at the next start
    lost,       // the executor no longer knows the run and it left no complete result
  };
  RunEnd() = default;
  RunEnd(Kind k) : kind(k) {}  // NOLINT(google-explicit-constructor): `return {RunEnd::lost};`
  Kind kind = failed;
  std::string metrics;  // the metrics document, JSON
  std::string summary;
  double wall_time = 0.0;  // [s]
  std::string error;
};

class Executor {
 public:
  virtual ~Executor() = default;
  virtual const char* name() const = 0;
  // Runs a queued job from the start. Blocks until the run ends, is stopped or detached.
  virtual RunEnd run(const JobRecord& job, const std::filesystem::path& partial, const RunHooks& hooks) = 0;
  // Follows a run started before the server restarted (job.executor_ref set). Executors whose
  // runs end with the server (the local one) never get here: such jobs are re-queued.
  virtual bool can_reattach() const { return false; }
  virtual RunEnd reattach(const JobRecord& job, const std::filesystem::path& partial, const RunHooks& hooks) {
    (void)job, (void)partial, (void)hooks;
    return {RunEnd::lost};
  }
};

}  // namespace recoat::server
