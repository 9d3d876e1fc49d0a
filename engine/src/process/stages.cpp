#include "process/stages.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include "state_io.hpp"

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
  if (!std::exchange(resuming_, false)) {
    begin();
    in_stage_ = {};
    in_stage_.at_start = sim_->steps_done();
    in_stage_.peak = std::max(rms_speed(*sim_, density), 10 * speed);
  }
  const auto limit = static_cast<std::uint64_t>(max_time / sim_->time_step());
  double& peak = in_stage_.peak;
  for (;;) {
    const std::uint64_t done = in_stage_.done;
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
    in_stage_.done += kSettleChunk;
    safe_point();
  }
  const double steps = double(sim_->steps_done() - in_stage_.at_start);
  expected_[stage_] = std::max(expected_[stage_], steps);
  report(name, 1.0);
  if (policy_.stage_ends) snapshot(name);
  finish(steps);
}

void StageRunner::move_wall(const char* name, std::size_t wall, const Vec3& velocity, double distance, bool midway) {
  stage_name_ = name;
  if (!std::exchange(resuming_, false)) {
    begin();
    in_stage_ = {};
    in_stage_.at_start = sim_->steps_done();
    sim_->set_wall_velocity(wall, velocity);
    in_stage_.steps = static_cast<std::uint64_t>(std::ceil(distance / (velocity.norm() * sim_->time_step())));
    in_stage_.midway_kept = !(midway && policy_.stage_ends);
  }
  const std::uint64_t steps = in_stage_.steps, before = in_stage_.done;
  expected_[stage_] = double(steps);
  // A resumed move goes on from a callback of the interrupted one: `before` is a multiple of
  // the interval, so the callbacks (and the kicks they synchronise) fall on the same steps.
  sim_->run(steps - before, [&](const Progress& p) {
    const std::uint64_t step = before + p.step;
    timed_snapshots();
    if (!in_stage_.midway_kept && 2 * step >= steps) {  // within one callback interval of half
      in_stage_.midway_kept = true;
      snapshot(std::string(name) + " (midway)");
    }
    in_stage_.done = step;
    // Reported (which may cancel) only once this step's business is done: a run cancelled here
    // can be checkpointed and continued.
    report(name, double(step) / double(steps));
    safe_point();
    return true;
  }, kMoveCallbackInterval);
  sim_->set_wall_velocity(wall, Vec3::Zero());
  if (policy_.stage_ends) snapshot(name);
  finish(double(sim_->steps_done() - in_stage_.at_start));
}

void StageRunner::checkpoint_every(double interval, std::function<void()> save) {
  checkpoint_interval_ = interval;
  checkpoint_ = std::move(save);
  last_checkpoint_ = std::chrono::steady_clock::now();
}

void StageRunner::safe_point() {
  if (!checkpoint_) return;
  if (std::chrono::duration<double>(std::chrono::steady_clock::now() - last_checkpoint_).count() < checkpoint_interval_)
    return;
  checkpoint_();
  last_checkpoint_ = std::chrono::steady_clock::now();
}

namespace {
void put_timing(detail::StateWriter& w, const StageTiming& t) {
  w.put(t.stage), w.put(t.steps), w.put(t.wall_time), w.put(t.phases), w.put(t.neighbor_rebuilds);
}
void get_timing(detail::StateReader& r, StageTiming& t) {
  r.get(t.stage), r.get(t.steps), r.get(t.wall_time), r.get(t.phases), r.get(t.neighbor_rebuilds);
}
}  // namespace

void StageRunner::save(detail::StateWriter& w) const {
  w.put(expected_), w.put<std::uint64_t>(stage_), w.put(stage_name_), w.put(next_snapshot_), w.put(done_before_);
  w.put(time_offset_);
  w.put_each(warnings);
  w.put<std::uint64_t>(snapshots.size());
  for (const auto& s : snapshots) w.put(s.stage), w.put(s.time), w.put(s.particles), w.put_each(s.walls);
  w.put<std::uint64_t>(timings.size());
  for (const auto& t : timings) put_timing(w, t);
  w.put(std::chrono::duration<double>(std::chrono::steady_clock::now() - stage_start_).count());
  w.put(phases_at_start_), w.put(rebuilds_at_start_);
  w.put(in_stage_);
}

void StageRunner::restore(detail::StateReader& r) {
  std::vector<double> expected;
  r.get(expected);
  if (expected.size() != expected_.size()) detail::StateReader::fail("stage count");
  expected_ = std::move(expected);
  stage_ = static_cast<std::size_t>(r.get<std::uint64_t>());
  if (stage_ >= expected_.size()) detail::StateReader::fail("stage index");
  r.get(stage_name_), r.get(next_snapshot_), r.get(done_before_), r.get(time_offset_);
  r.get_each(warnings);
  snapshots.resize(r.get_count(8));
  for (auto& s : snapshots) r.get(s.stage), r.get(s.time), r.get(s.particles), r.get_each(s.walls);
  timings.resize(r.get_count(8));
  for (auto& t : timings) get_timing(r, t);
  double elapsed = 0;
  r.get(elapsed);
  stage_start_ = std::chrono::steady_clock::now() -
                 std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(elapsed));
  r.get(phases_at_start_), r.get(rebuilds_at_start_), r.get(in_stage_);
  if (in_stage_.done > in_stage_.steps && in_stage_.steps > 0) detail::StateReader::fail("stage progress");
  resuming_ = true;
}

void StageRunner::skip(const char* name, double steps) {
  stage_name_ = name;
  report(name, 1.0);
  done_before_ += steps;
  ++stage_;
}

}  // namespace recoat::process
