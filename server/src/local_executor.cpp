#include "local_executor.hpp"

#include <cerrno>
#include <chrono>
#include <cstdio>

#include <nlohmann/json.hpp>

#include "recoat/run_spec.hpp"
#include "run_errors.hpp"

namespace recoat::server {
namespace fs = std::filesystem;

RunEnd LocalExecutor::run(const JobRecord& job, const fs::path& partial, const RunHooks& hooks) {
  hooks.submitted("");
  hooks.started();
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(config_.max_run_seconds);
  bool timed_out = false;
  double last_progress = 0;
  std::string last_stage;
  RunEnd end;
  try {
    errno = 0;  // read after a failure: ENOSPC names a full disk
    const RunOutcome o = run_spec(
        nlohmann::json::parse(job.spec), job.spec, partial, config_.threads,
        [&](const RunProgress& p) {
          last_progress = p.overall;
          last_stage = p.stage;
          hooks.progress(p.overall, p.stage);
          if (std::chrono::steady_clock::now() > deadline) timed_out = true;
          return hooks.keep_going() && !timed_out;
        },
        config_.settled_beds, config_.settled_beds_max_bytes,
        config_.checkpoint_seconds > 0 ? RunCheckpoint{checkpoint_of(partial), config_.checkpoint_seconds}
                                       : RunCheckpoint{});
    end.kind = RunEnd::succeeded;
    end.metrics = o.metrics.dump();
    end.summary = o.summary;
    end.wall_time = o.wall_time;
    return end;
  } catch (const Cancelled&) {
    if (timed_out && hooks.keep_going()) {
      end.error = "stopped after " + short_number(config_.max_run_seconds) +
                  " s of wall-clock time, this server's limit for one run (--max-run-seconds), at " +
                  short_number(100 * last_progress) + " % (" + last_stage + ")";
    } else {
      end.kind = RunEnd::stopped;
    }
  } catch (...) {
    end.error = describe_run_failure(std::current_exception(), partial.parent_path());
  }
  std::error_code ec;
  fs::remove_all(partial, ec);
  return end;
}

}  // namespace recoat::server
