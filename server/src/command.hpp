#pragma once
// Runs a program (no shell: arguments go through as they are) and collects what it prints. The
// Slurm executor's only way to talk to Slurm: sbatch, squeue, scontrol, scancel are its API.
#include <chrono>
#include <string>
#include <vector>

namespace recoat::server {

struct CommandResult {
  int exit_code = -1;  // the program's exit status; -1 when it could not start or was killed
  bool timed_out = false;
  std::string out, err;  // what it wrote to stdout and stderr (each cut at 1 MiB)
  bool ok() const { return exit_code == 0 && !timed_out; }
};

// argv[0] is looked up on PATH. A program still running after `timeout` is killed (SIGKILL).
CommandResult run_command(const std::vector<std::string>& argv,
                          std::chrono::milliseconds timeout = std::chrono::seconds(30));

}  // namespace recoat::server
