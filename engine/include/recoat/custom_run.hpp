#pragma once
// The `custom` scene kind: an explicit Scene (particles, walls with velocities, gravity) run for
// a duration, with the particles and diagnostics recorded at a fixed interval. How users (and
// our tests) check single contacts and calibrate.
#include <vector>

#include "recoat/simulation.hpp"

namespace recoat {

struct CustomSpec {
  Scene scene;
  SimulationOptions options;
  double duration = 0.0;           // [s]
  double snapshot_interval = 0.0;  // [s]; 0: only the start and the end
};

struct CustomResult {
  struct Frame {
    double time = 0.0;  // [s]
    ParticleSnapshot particles;
    Diagnostics diagnostics;
    std::vector<Vec3> wall_force;  // force on each wall [N]
    std::vector<Wall> walls;       // where each wall stood
  };
  std::vector<Frame> frames;  // t = 0, every interval, the end
  std::vector<RemovedParticle> removed;
  Domain domain;
  std::uint64_t steps = 0;
  double time_step = 0.0;
  int threads = 0;
};

// The run's time step and its steps and simulated time. Validates the spec and its scene.
RunPlan plan_custom(const CustomSpec& spec);
// progress(fraction) returning false cancels (throws Cancelled).
CustomResult run_custom(const CustomSpec& spec, const std::function<bool(double)>& progress = {});

}  // namespace recoat
