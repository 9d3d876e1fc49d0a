#include "recoat/custom_run.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace recoat {

namespace {

void validate_run(const CustomSpec& spec) {
  std::vector<FieldError> errors;
  if (!(spec.duration > 0 && std::isfinite(spec.duration))) errors.push_back({"duration", std::to_string(spec.duration), "> 0 [s]"});
  if (!(spec.snapshot_interval >= 0 && std::isfinite(spec.snapshot_interval)))
    errors.push_back({"output.interval", std::to_string(spec.snapshot_interval), ">= 0 [s]"});
  if (!errors.empty()) throw InvalidScene(std::move(errors));
}

}  // namespace

RunPlan plan_custom(const CustomSpec& spec) {
  validate_run(spec);
  if (auto errors = validate(spec.scene, spec.options); !errors.empty()) throw InvalidScene(std::move(errors));
  const double dt = planned_time_step(spec.scene, spec.options);
  const double steps = std::max(0.0, std::round(spec.duration / dt));
  return RunPlan::of(dt, steps);
}

CustomResult run_custom(const CustomSpec& spec, const std::function<bool(double)>& progress) {
  validate_run(spec);
  Simulation sim(spec.scene, spec.options);
  CustomResult out;
  out.domain = spec.scene.domain;
  out.time_step = sim.time_step();
  out.threads = sim.threads();
  auto frame = [&] {
    CustomResult::Frame f{sim.time(), sim.snapshot(), sim.diagnostics(), {}, {}};
    for (std::size_t w = 0; w < sim.wall_count(); ++w) {
      f.wall_force.push_back(sim.wall_force(w));
      f.walls.push_back(sim.wall(w));
    }
    out.frames.push_back(std::move(f));
  };
  const auto total = static_cast<std::uint64_t>(std::llround(spec.duration / sim.time_step()));
  const std::uint64_t every =
      spec.snapshot_interval > 0 ? std::max<std::uint64_t>(1, std::llround(spec.snapshot_interval / sim.time_step())) : total;
  frame();
  for (std::uint64_t done = 0; done < total;) {
    const std::uint64_t n = std::min(every, total - done);
    // Progress (and with it cancelling) every 1000 steps, not only at the frames.
    sim.run(n, [&](const Progress& p) {
      return !progress || p.step == p.total || progress(double(done + p.step) / double(total));
    });
    done += n;
    frame();
    if (progress && !progress(double(done) / double(total))) throw Cancelled();
  }
  out.removed = sim.removed();
  out.steps = sim.steps_done();
  return out;
}

}  // namespace recoat
