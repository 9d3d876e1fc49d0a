#include "process/stages.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace recoat::process {

double settle_step_bound(double max_time, double dt) {
  const double chunk = double(kSettleChunk);
  return std::ceil(std::floor(max_time / dt) / chunk) * chunk;
}

double rms_speed(const Simulation& sim, double density) {
  const Diagnostics d = sim.diagnostics();
  double mass = 0;
  for (double r : sim.snapshot().radius) mass += 4.0 / 3.0 * std::numbers::pi * r * r * r * density;
  return mass > 0 ? std::sqrt(2 * (d.kinetic_translational + d.kinetic_rotational) / mass) : 0.0;
}

StageRunner::StageRunner(std::vector<double> expected, RecoatingProgress progress, SnapshotPolicy policy)
    : expected_(std::move(expected)), progress_(std::move(progress)), policy_(policy),
      next_snapshot_(policy.interval) {}

void StageRunner::attach(Simulation& sim, double time_offset, WallsNow walls_now) {
  sim_ = &sim;
  time_offset_ = time_offset;
  walls_now_ = std::move(walls_now);
}

void StageRunner::report(const char* name, double fraction) {
  fraction = std::clamp(fraction, 0.0, 1.0);
  double total = done_before_;
  for (std::size_t k = stage_; k < expected_.size(); ++k) total += expected_[k];
  const double now = done_before_ + fraction * expected_[stage_];
  const RecoatingStage r{name, fraction, stage_, expected_.size(), total > 0 ? std::min(1.0, now / total) : 0.0};
  if (progress_ && !progress_(r)) throw Cancelled();
}

void StageRunner::snapshot(const std::string& label) {
  snapshots.push_back({label, time_offset_ + sim_->time(), sim_->snapshot(), walls_now_()});
}

// Checked between chunks of at most 500 steps (2 ms at the default step).
void StageRunner::timed_snapshots() {
  if (policy_.interval <= 0) return;
  while (time_offset_ + sim_->time() >= next_snapshot_) {
    snapshot(stage_name_ + " (timed)");
    next_snapshot_ += policy_.interval;
  }
}

void StageRunner::begin() {
  stage_start_ = std::chrono::steady_clock::now();
  phases_at_start_ = sim_->phase_times();
  rebuilds_at_start_ = sim_->diagnostics().neighbor_rebuilds;
}

void StageRunner::finish(double steps) {
  const PhaseTimes now = sim_->phase_times();
  PhaseTimes p;
  p.integrate = now.integrate - phases_at_start_.integrate;
  p.neighbor_build = now.neighbor_build - phases_at_start_.neighbor_build;
  p.forces = now.forces - phases_at_start_.forces;
  p.checks = now.checks - phases_at_start_.checks;
  timings.push_back({stage_name_, static_cast<std::uint64_t>(steps),
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - stage_start_).count(), p,
                     sim_->diagnostics().neighbor_rebuilds - rebuilds_at_start_});
  done_before_ += steps;
  expected_[stage_] = steps;
  ++stage_;
}

void StageRunner::settle(const char* name, double speed, double max_time, double density) {
  stage_name_ = name;
  begin();
  const std::uint64_t at_start = sim_->steps_done();
  const auto limit = static_cast<std::uint64_t>(max_time / sim_->time_step());
  double peak = std::max(rms_speed(*sim_, density), 10 * speed);
  for (std::uint64_t done = 0;; done += kSettleChunk) {
    const double v = rms_speed(*sim_, density);
    // Progress: the rms speed's way down from its peak so far to `speed`, on a log scale. A
    // powder placed at rest (a fresh grid) is slow before it has fallen, so the first report is
    // 0, not "settled"; while the powder falls the peak rises with it and the fraction stays low.
    peak = std::max(peak, v);
    report(name, done == 0 ? 0.0 : std::log(peak / std::max(v, speed)) / std::log(peak / speed));
    if (v < speed && done > 0) break;
    if (done >= limit) {
      warnings.push_back(std::string(name) + ": not settled after max_settle_time (rms speed " + std::to_string(v) + " m/s)");
      break;
    }
    sim_->run(kSettleChunk);
    timed_snapshots();
  }
  const double steps = double(sim_->steps_done() - at_start);
  expected_[stage_] = std::max(expected_[stage_], steps);
  report(name, 1.0);
  if (policy_.stage_ends) snapshot(name);
  finish(steps);
}

void StageRunner::move_wall(const char* name, std::size_t wall, const Vec3& velocity, double distance, bool midway) {
  stage_name_ = name;
  begin();
  const std::uint64_t at_start = sim_->steps_done();
  sim_->set_wall_velocity(wall, velocity);
  const auto steps = static_cast<std::uint64_t>(std::ceil(distance / (velocity.norm() * sim_->time_step())));
  expected_[stage_] = double(steps);
  bool midway_kept = !(midway && policy_.stage_ends);
  sim_->run(steps, [&](const Progress& p) {
    report(name, p.fraction());
    timed_snapshots();
    if (!midway_kept && 2 * p.step >= p.total) {  // within one callback interval of half
      midway_kept = true;
      snapshot(std::string(name) + " (midway)");
    }
    return true;
  }, 500);
  sim_->set_wall_velocity(wall, Vec3::Zero());
  if (policy_.stage_ends) snapshot(name);
  finish(double(sim_->steps_done() - at_start));
}

void StageRunner::skip(const char* name, double steps) {
  stage_name_ = name;
  report(name, 1.0);
  done_before_ += steps;
  ++stage_;
}

}  // namespace recoat::process
