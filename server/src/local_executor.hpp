#pragma once
// Runs jobs in this process: the engine through run_spec on the calling worker thread. Its runs
// end with the server (a restart re-queues them, and they continue from their checkpoint,
// checkpoint_of(partial)), and it enforces --max-run-seconds itself.
#include <cstdint>
#include <filesystem>

#include "executor.hpp"

namespace recoat::server {

struct LocalExecutorConfig {
  int threads = 1;                        // engine threads per job
  std::filesystem::path settled_beds;     // the settled-bed cache folder (DATA/settled-beds)
  std::uintmax_t settled_beds_max_bytes = 0;
  double max_run_seconds = 21600;         // [s] wall clock of one run before it is failed
  double checkpoint_seconds = 600;        // [s] between a run's checkpoints (0: none)
};

class LocalExecutor : public Executor {
 public:
  explicit LocalExecutor(LocalExecutorConfig config) : config_(std::move(config)) {}
  const char* name() const override { return "local"; }
  RunEnd run(const JobRecord& job, const std::filesystem::path& partial, const RunHooks& hooks) override;

 private:
  LocalExecutorConfig config_;
};

}  // namespace recoat::server
