#pragma once
// Runs the stages of a process on a Simulation: settles and wall moves, with progress by time
// steps over all stages, cancellation, and snapshots at stage ends, at a simulated-time interval
// and midway through a move. The recoating and packing runs are sequences of its calls.
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "recoat/recoating.hpp"

namespace recoat::detail {
class StateWriter;
class StateReader;
}  // namespace recoat::detail

namespace recoat::process {

// A settle runs in chunks of this many steps until the rms speed is low or
// floor(max_settle_time / dt) steps are done or passed.
constexpr std::uint64_t kSettleChunk = 500;
// A wall move reports progress (and may keep a checkpoint) every this many steps.
constexpr std::uint64_t kMoveCallbackInterval = 500;

// floor(max_time / dt) rounded up to whole chunks: the most steps a settle can take.
double settle_step_bound(double max_time, double dt);

// Root-mean-square speed sqrt(2 KE / M), rotation included: the settling criterion.
double rms_speed(const Simulation& sim, double density);

struct SnapshotPolicy {
  bool stage_ends = true;
  double interval = 0;  // [s] of simulated time (0: none)
};

class StageRunner {
 public:
  using Snapshot = RecoatingResult::Snapshot;
  // Where the walls stand now (the scene a snapshot shows may have more walls than the one
  // simulated, as in the reservoir's settle).
  using WallsNow = std::function<std::vector<Wall>()>;

  // `expected` holds each stage's expected steps (the overall fraction's weights); progress
  // may be empty and returns false to cancel.
  StageRunner(std::vector<double> expected, RecoatingProgress progress, SnapshotPolicy policy);

  // The simulation the next stages run on; its time starts at `time_offset` of the process.
  void attach(Simulation& sim, double time_offset, WallsNow walls_now);

  // Settle until the rms speed is below `speed`, checked every kSettleChunk steps, or for
  // floor(max_time / dt) steps at most (then a warning).
  void settle(const char* name, double speed, double max_time, double density);
  // Move a wall by `distance` at `velocity`, then stop it; `midway` also keeps a snapshot
  // half-way through.
  void move_wall(const char* name, std::size_t wall, const Vec3& velocity, double distance, bool midway = false);
  // A stage done elsewhere (a settled bed from a store) in this many steps.
  void skip(const char* name, double steps);

  void set_expected(std::size_t stage, double steps) { expected_[stage] = steps; }
  std::size_t stage() const { return stage_; }

  // Checkpoints: from now on, at the safe points of the stages (between a settle's chunks, at
  // a move's progress callbacks, where the attached simulation is at a whole step and
  // save_state continues it bit for bit), `save` is called once `interval` seconds of wall
  // clock have passed since the last call (or since this one). A Cancelled thrown by the
  // progress callback leaves the runner at such a point too: save() may be called after it.
  void checkpoint_every(double interval, std::function<void()> save);
  // The runner's part of a checkpoint, the stage in progress included; restore() makes the
  // next settle() or move_wall() call continue that stage where it was (the simulation must
  // have been restored to the same moment).
  void save(detail::StateWriter& w) const;
  void restore(detail::StateReader& r);

  std::vector<std::string> warnings;
  std::vector<Snapshot> snapshots;
  std::vector<StageTiming> timings;

 private:
  void begin();
  void report(const char* name, double fraction);
  void timed_snapshots();
  void snapshot(const std::string& label);
  void finish(double steps);

  std::vector<double> expected_;
  RecoatingProgress progress_;
  SnapshotPolicy policy_;
  Simulation* sim_ = nullptr;
  double time_offset_ = 0;
  WallsNow walls_now_;
  std::size_t stage_ = 0;
  std::string stage_name_ = "settle";
  double next_snapshot_ = 0;
  double done_before_ = 0;  // steps of the finished stages
  std::chrono::steady_clock::time_point stage_start_;
  PhaseTimes phases_at_start_;
  std::uint64_t rebuilds_at_start_ = 0;

  // Where the stage in progress is, kept up to date at its safe points.
  struct InStage {
    std::uint64_t at_start = 0;  // simulation steps when the stage began
    std::uint64_t done = 0;      // settle: steps of the chunks done; move: steps of its run() done
    std::uint64_t steps = 0;     // move: steps of the whole move
    double peak = 0;             // settle: the rms speed's peak so far
    bool midway_kept = false;    // move
  };
  InStage in_stage_;
  bool resuming_ = false;  // the next stage call continues in_stage_
  void safe_point();
  double checkpoint_interval_ = 0;
  std::function<void()> checkpoint_;
  std::chrono::steady_clock::time_point last_checkpoint_;
};

}  // namespace recoat::process
