#pragma once
#include <cstdint>

namespace recoat {

// Whole-system quantities at one instant (Simulation::diagnostics()). Energies in J.
// dissipated_work is the energy balance E(0) + wall_work - E(t): what damping, friction and
// the adhesion cut-off step took out; it is ~0 for an elastic, frictionless scene.
struct Diagnostics {
  std::uint64_t step = 0;
  double time = 0.0;                  // [s]
  std::uint64_t particles = 0;
  std::uint64_t removed = 0;          // particles that left the domain so far
  double kinetic_translational = 0.0;
  double kinetic_rotational = 0.0;
  double potential_elastic = 0.0;     // normal, tangential and rolling springs
  double potential_adhesive = 0.0;    // -integral of the adhesive force from g* (<= 0)
  double potential_gravity = 0.0;     // -sum m g.x
  double wall_work = 0.0;             // work done on the particles by moving walls
  double total_energy = 0.0;          // sum of the kinetic and potential terms
  double dissipated_work = 0.0;
  double max_relative_overlap = 0.0;  // max delta / min(R_i, R_j) over contacts, walls included
  double peak_relative_overlap = 0.0; // the largest max_relative_overlap of any step so far
  double coordination_number = 0.0;   // mean contacts per particle (pairs count for both)
  std::uint64_t contacts_particle = 0;
  std::uint64_t contacts_wall = 0;
  std::uint64_t at_rest = 0;          // particles with speed below rest_speed
  std::uint64_t asleep = 0;           // particles asleep (SleepOptions)
  double max_speed = 0.0;             // [m/s]
  std::uint64_t neighbor_rebuilds = 0;
};

// Where and when the largest relative overlap of a run so far happened (Simulation::overlap_peak()):
// a large peak reads differently as a squeeze against a driven wall than between two particles.
struct OverlapPeak {
  double relative = 0.0;           // as Diagnostics::peak_relative_overlap
  double time = 0.0;               // [s]
  std::uint64_t step = 0;
  std::uint64_t particle_id = 0;
  std::int64_t partner_id = -1;    // the other particle's id, or -1: a wall
  std::int32_t wall = -1;          // the wall's index (Simulation::wall) when partner_id is -1
  double position[3] = {0, 0, 0};  // [m] the particle's centre
};

// Wall-clock seconds spent in each part of the time step since construction: where the time
// goes, for benchmarks (Simulation::phase_times()).
struct PhaseTimes {
  double integrate = 0.0;       // the two half kicks and the drift
  double neighbor_build = 0.0;  // re-sort, pair and wall lists, history transfer
  double forces = 0.0;          // pair and wall kernels
  double checks = 0.0;          // stability guards, sleep checks, diagnostics log
};

}  // namespace recoat
