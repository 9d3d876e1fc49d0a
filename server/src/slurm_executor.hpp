#pragma once
// Runs each job as a Slurm batch job: a generated script that runs `recoat run SPEC -o
// DATA/jobs/ID.partial` on a compute node. Slurm is reached only through its commands (sbatch,
// squeue, scontrol, scancel; sacct only where accounting answers, for a job slurmctld has
// forgotten), so any Slurm the server's host can submit to will do. DATA must be a folder the compute nodes see at the same path.
//
// In the job's folder (hidden: not in the manifest, never served): .spec.json, .batch.sh,
// .slurm.log (the batch job's output), .progress.json and .outcome.json (written by `recoat run
// --progress-file/--outcome`). The Slurm job id is stored with the job ("slurm:ID"), so a
// server that stops or dies leaves its Slurm jobs running and re-attaches them when it starts.
// A run the cluster takes away (NODE_FAIL, BOOT_FAIL, PREEMPTED) ends `lost`, so the service
// re-queues it, and the next batch job continues from DATA/jobs/ID.checkpoint.
#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "executor.hpp"

namespace recoat::server {

struct SlurmConfig {
  std::string partition, account;  // empty: the cluster's defaults
  int cpus_per_task = 1;           // also the run's engine threads
  std::vector<std::string> extra;  // more sbatch options, as the site needs them
  std::filesystem::path recoat;    // the runner, at a path the compute nodes see
  std::filesystem::path data_dir;  // absolute
  double max_run_seconds = 21600;  // [s] caps --time
  double checkpoint_seconds = 600;  // [s] the run's checkpoints (recoat run --checkpoint), 0: none
  // --time is the plan's bound of the work at this cost, plus a minute, rounded up to minutes.
  double seconds_per_particle_step = 4e-7;  // [s] per particle-step on one CPU: 3x the slowest seen
  std::chrono::milliseconds poll_interval{1000};  // one squeue for all followed jobs per interval
};

class SlurmExecutor : public Executor {
 public:
  explicit SlurmExecutor(SlurmConfig config);
  ~SlurmExecutor() override;
  const char* name() const override { return "slurm"; }
  RunEnd run(const JobRecord& job, const std::filesystem::path& partial, const RunHooks& hooks) override;
  bool can_reattach() const override { return true; }
  RunEnd reattach(const JobRecord& job, const std::filesystem::path& partial, const RunHooks& hooks) override;

  // The sbatch --time of a job [minutes].
  long time_limit_minutes(const JobRecord& job) const;

 private:
  class Queue;  // the poller: one squeue per interval for every job followed
  RunEnd submit_and_follow(const JobRecord& job, const std::filesystem::path& partial, const RunHooks& hooks,
                           std::string& slurm_id);
  RunEnd follow(const std::string& slurm_id, const JobRecord& job, const std::filesystem::path& partial,
                const RunHooks& hooks);
  RunEnd finish(const std::string& slurm_id, const std::string& state, const std::string& reason,
                const JobRecord& job, const std::filesystem::path& partial);
  RunEnd cancel(const std::string& slurm_id, const std::filesystem::path& partial);
  RunEnd result_or_lost(const std::string& slurm_id, const JobRecord& job, const std::filesystem::path& partial);
  void keep_log_and_remove(const JobRecord& job, const std::filesystem::path& partial) const;

  SlurmConfig config_;
  std::unique_ptr<Queue> queue_;
};

}  // namespace recoat::server
