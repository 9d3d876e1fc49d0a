#pragma once
// Simulation runs a Scene: velocity Verlet (kick-drift-kick) with rotation, cell-grid Verlet
// lists, composed contact laws, stability guards. Construction validates the whole scene and
// throws InvalidScene listing every bad field; forces are evaluated once at t = 0.
//
//   recoat::Simulation sim(scene, options);
//   sim.run(10000, [](const recoat::Progress& p) { show(p.fraction()); return true; });
//   auto d = sim.diagnostics();
//   auto state = sim.snapshot();  // particles ordered by stable id
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "recoat/diagnostics.hpp"
#include "recoat/errors.hpp"
#include "recoat/scene.hpp"

namespace recoat {

struct Progress {
  std::uint64_t step = 0;   // steps done in this run() call
  std::uint64_t total = 0;  // steps asked for in this run() call
  double time = 0.0;        // simulation time [s]
  double fraction() const { return total ? double(step) / double(total) : 1.0; }
};
// Return false to stop: run() then throws Cancelled, leaving the state at a whole step.
using ProgressCallback = std::function<bool(const Progress&)>;

// Current particle state, ordered by stable id (storage order changes when particles are
// re-sorted along the cell grid, so it is never exposed).
struct ParticleSnapshot {
  std::vector<std::uint64_t> id;
  std::vector<Vec3> position, velocity, angular_velocity;
  std::vector<Vec3> force, torque;  // interaction forces and moments of the last evaluation
  std::vector<double> radius;
  std::vector<int> material;
  std::size_t size() const { return id.size(); }
  std::size_t index_of(std::uint64_t stable_id) const;  // throws std::out_of_range
};

struct RemovedParticle {
  std::uint64_t id = 0;
  Vec3 position = Vec3::Zero();
  Vec3 velocity = Vec3::Zero();
  double radius = 0.0;
  double time = 0.0;  // [s] when it left the domain
};

// The time step a Simulation of this scene with these options uses, known before it is built
// (the server's cost limit plans with it).
double planned_time_step(const Scene& scene, const SimulationOptions& options);

// What a run will cost, known before it starts: its time step and upper bounds of its steps
// and simulated time, whatever its settles do. Each scene kind plans its own (plan_recoating,
// plan_packing, plan_custom).
struct RunPlan {
  double time_step = 0.0;           // [s]
  double max_steps = 0.0;           // a double: a tiny step can ask for more than 2^64
  double max_simulated_time = 0.0;  // [s]
  // The time bound leaves room for the rounding of a time summed step by step.
  static RunPlan of(double time_step, double max_steps) {
    return {time_step, max_steps, max_steps * time_step * (1 + 1e-6)};
  }
};

class Simulation {
 public:
  explicit Simulation(Scene scene, SimulationOptions options = {});
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;

  // Advances n steps. The callback, if any, is called every callback_interval steps and at
  // the end. Throws UnstableRun (state left as it was when the guard fired) or Cancelled.
  void run(std::uint64_t steps, const ProgressCallback& callback = {},
           std::uint64_t callback_interval = 1000);
  void step() { run(1); }

  double time() const;
  double time_step() const;
  // 0.2 * sqrt(m_min / k_N,max): the bound of docs/model.md section 2 for this scene.
  double critical_time_step() const;
  std::uint64_t steps_done() const;
  std::size_t particle_count() const;
  int threads() const;  // OpenMP threads actually used

  Diagnostics diagnostics() const;  // computed on demand; advances no history
  OverlapPeak overlap_peak() const;  // where peak_relative_overlap was reached
  PhaseTimes phase_times() const;
  // Diagnostics recorded every options().diagnostics_interval steps (and at step 0).
  const std::vector<Diagnostics>& diagnostics_log() const;
  ParticleSnapshot snapshot() const;
  const std::vector<RemovedParticle>& removed() const;

  std::size_t wall_count() const;
  Wall wall(std::size_t index) const;           // with its current position
  Vec3 wall_force(std::size_t index) const;     // force the particles exert on it [N]
  void set_wall_velocity(std::size_t index, const Vec3& velocity);
  void set_gravity(const Vec3& gravity);

  // The whole changing state (particles in storage order, neighbour lists with their contact
  // history, walls, energy bookkeeping, time and step count) as bytes, for a checkpoint. A
  // Simulation built from the same scene and options (thread count included) that restores it
  // takes bit for bit the steps this one would take from here. Call between run() calls or
  // from a run() callback; not for the reference force path.
  std::string save_state() const;
  // Throws std::invalid_argument (and changes nothing) if the bytes are damaged or are the state
  // of another scene, time step or thread count.
  void restore_state(std::string_view state);

  const Scene& scene() const;  // as validated (plane normals unit length)
  const SimulationOptions& options() const;

  // Pair set of the current neighbour lists as (smaller id, larger id), sorted; for tests of
  // the neighbour search against the brute-force reference.
  std::vector<std::pair<std::uint64_t, std::uint64_t>> neighbor_pairs() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Validates without running; returns every error found (empty when the scene is valid).
std::vector<FieldError> validate(const Scene& scene, const SimulationOptions& options);

}  // namespace recoat
