#pragma once
// A Scene describes a DEM problem and computes nothing: particles, materials, walls, the
// interaction classes and the domain. Simulation (simulation.hpp) validates it once and runs it.
// SI units throughout; x is the recoating direction and z the build-platform normal.
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "recoat/contact_law.hpp"
#include "recoat/vec.hpp"

namespace recoat {

struct Material {
  std::string name = "Ti-6Al-4V";
  double density = 4430.0;  // [kg/m^3]
};

struct Particle {
  Vec3 position = Vec3::Zero();          // [m]
  Vec3 velocity = Vec3::Zero();          // [m/s]
  Vec3 angular_velocity = Vec3::Zero();  // [rad/s]
  double radius = 0.0;                   // [m]
  int material = 0;                      // index into Scene::materials
  std::uint64_t id = 0;                  // stable id, unique in the scene
  // A fixed particle keeps its initial velocity and angular velocity whatever acts on it
  // (a driven sphere, e.g. to pull a pair apart); it still exerts forces on the others.
  bool fixed = false;
};

// Half-space boundary {x : (x - point) . normal >= 0}; particles live on the normal side.
struct Plane {
  Vec3 point = Vec3::Zero();
  Vec3 normal = Vec3::UnitZ();  // need not be unit length; normalised on validation
};

// Solid axis-aligned box [lo, hi]; contact on faces, edges and corners by closest point.
struct Box {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
};

struct Wall {
  std::string name;                  // e.g. "substrate", "blade", "reservoir_piston"
  std::variant<Plane, Box> shape;
  Vec3 velocity = Vec3::Zero();      // rigid translation [m/s]; Simulation can change it later
  int interaction = 0;               // index into Scene::interactions
};

// The box particles may occupy. Periodic directions wrap; in the others a particle whose
// centre leaves [lo, hi] is removed and recorded (Simulation::removed()).
struct Domain {
  Vec3 lo = Vec3::Zero();
  Vec3 hi = Vec3::Zero();
  bool periodic[3] = {false, true, false};
  // Regions a particle is removed from (and recorded) as soon as its centre enters, as if it
  // had left the domain: powder that can no longer touch anything that matters (the overflow
  // pit) stops costing steps. A sink spans every periodic direction whole; along the others it
  // is [lo, hi].
  std::vector<Box> sinks;
};

struct Scene {
  Domain domain;
  Vec3 gravity = Vec3(0.0, 0.0, -9.81);  // [m/s^2]
  std::vector<Material> materials = {Material{}};
  // interactions[0] is particle-particle; walls refer to any entry by index.
  std::vector<ContactLaw> interactions = {ContactLaw{}};
  std::vector<Particle> particles;
  std::vector<Wall> walls;
};

enum class NeighborSearch {
  cell_grid,   // cell grid + Verlet lists (the fast path)
  brute_force  // all pairs, O(N^2): the reference the tests hold the fast path to
};

enum class ForcePath {
  fast,      // the kernels over the neighbour lists, split between threads
  reference  // every pair and wall in id order on one thread, history by id: what the tests
             // hold the fast path to (slow, O(N^2); no sleeping)
};

// Particles at rest far from any moving wall sleep: they are neither integrated nor do their
// contacts with other sleepers cost anything, until something moving comes within reach.
// Every check_interval steps a free particle counts as calm when |v| < speed, |w| R < speed and
// its net acceleration |F/m + g| < acceleration; calm at `window` seconds' worth of consecutive
// checks and farther than wake_distance from every moving wall, it falls asleep (v = w = 0).
// A sleeper wakes when a moving wall comes within wake_distance, or when an awake particle of
// its pair list within the list's reach is moving (|v| or |w| R above 2 x speed, or acceleration
// above 2 x acceleration: the factor 2 keeps a calm neighbour from waking the bed). Between
// checks a sleeper acts on awake particles as an immovable sphere; its static wall contacts are
// not evaluated (the force on a static wall then misses them). Off by default in the engine and
// in the packing and custom kinds; on in the recoating process (recoating_options(); its error
// against the seed-to-seed spread is measured in bench/README.md).
struct SleepOptions {
  bool enabled = false;
  double speed = 2e-4;         // [m/s]
  double acceleration = 2.0;   // [m/s^2]
  double window = 5e-4;        // [s]
  std::uint64_t check_interval = 10;  // steps
  double wake_distance = 0.0;  // [m] surface-to-wall distance; 0: the largest diameter + skin
};

struct SimulationOptions {
  // Time step [s]. 0 selects 0.2*sqrt(m_min/k_N,max) (docs/model.md section 2), shortened by
  // zeta(0.4)/zeta_max for laws more strongly damped than e = 0.4 (zeta the damping ratio). A
  // larger value is refused unless allow_unsafe_time_step is set.
  double time_step = 0.0;
  // With time_step = 0 the step is time_step_factor * sqrt(m_min/k_N,max); above 0.2 only with
  // allow_unsafe_time_step (bench/ measures the error of larger factors).
  double time_step_factor = 0.2;
  bool allow_unsafe_time_step = false;
  int threads = 0;  // OpenMP threads; 0 = OpenMP's default
  NeighborSearch neighbor_search = NeighborSearch::cell_grid;
  ForcePath force_path = ForcePath::fast;
  // Verlet skin [m]; 0 selects half the smallest radius. Lists are rebuilt when some particle
  // has moved more than half of it (or, for walls, particle plus wall travel exceeds it).
  double skin = 0.0;
  bool sort_particles = true;  // re-order particle storage along the cell grid on rebuild
  // false runs the adhesion kernel even where surface energy is zero (it then adds exactly zero):
  // for benchmarks that measure what compiling it out saves.
  bool skip_inactive_adhesion = true;
  // Stability guards. A run stops with UnstableRun when a relative overlap delta/min(R_i,R_j)
  // exceeds max_relative_overlap, on any NaN/Inf, or when the kinetic energy exceeds
  // kinetic_energy_factor times the energy that could have been supplied (initial energy +
  // gravity potential available in the domain + wall work + adhesive energy released).
  // The overlap default is 1.5 (the smaller sphere's centre half a radius past the other's
  // surface), not 0.10: with the paper's soft contacts (k_N = 0.05 N/m) free-fall settling of ten
  // layers peaks at 16-20 %, a particle jammed under the rigid blade at 10 mm/s at 46 %, and at
  // 100 mm/s with mu = 0.8 (gamma_0, a half-width paper bed) at 104 %, squeezed between the
  // blade's underside and the top of the reservoir's wall, then let go, without instability; a
  // numerical runaway passes any such limit within a few steps and creates energy.
  double max_relative_overlap = 1.5;
  double kinetic_energy_factor = 2.0;
  std::uint64_t energy_check_interval = 50;  // steps between kinetic-energy guard checks
  double rest_speed = 1e-4;  // [m/s] a particle slower than this counts as at rest
  // Record Diagnostics every this many steps into Simulation::diagnostics_log() (0: never; the
  // energy pass then runs only when diagnostics() is called).
  std::uint64_t diagnostics_interval = 0;
  SleepOptions sleep;
};

}  // namespace recoat
