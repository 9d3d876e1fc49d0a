#pragma once
#include <memory>
#include <vector>

#include "forces.hpp"
#include "neighbors/neighbor_search.hpp"
#include "reference_forces.hpp"
#include "recoat/simulation.hpp"

namespace recoat {

struct Simulation::Impl {
  Scene scene;
  SimulationOptions opt;
  detail::PeriodicBox box;
  detail::ParticleStore p;
  detail::ForceField field;
  std::unique_ptr<detail::ReferenceForces> reference;  // ForcePath::reference only
  detail::PairList pairs, spare_pairs;
  std::vector<detail::WallState> walls;
  std::vector<detail::WallList> wall_lists;
  detail::CellGrid grid;

  int threads = 1;
  double dt = 0.0, dt_crit = 0.0, skin = 0.0;
  double pair_extra = 0.0;  // adhesion reach + skin: the pair-list distance beyond contact
  double time = 0.0;
  std::uint64_t steps = 0, rebuilds = 0;
  bool need_rebuild = true;
  bool broken = false;  // a guard fired: the state is not trusted any more
  std::vector<RemovedParticle> removed;
  // Particles seen outside the domain (or in a sink) since the last rebuild, with where and when
  // they left. The next rebuild removes them: leaving alone does not pay for one, unless none
  // has come for kRemovalDelay steps after the first of them.
  std::vector<std::pair<detail::Index, RemovedParticle>> leaving;
  std::size_t outside_seen = 0;  // how many were outside at the last look
  std::uint64_t leaving_since = 0;
  static constexpr std::uint64_t kRemovalDelay = 16;
  std::vector<Diagnostics> log;
  detail::ForceTally tally;
  double peak_overlap = 0.0;
  OverlapPeak overlap_peak;  // where peak_overlap was reached

  // Energy bookkeeping for the dissipated-work balance and the kinetic-energy guard.
  double energy0 = 0.0, wall_work = 0.0, wall_power = 0.0;
  double budget0 = 0.0;  // E(0) - min over the domain of the gravity potential
  double removed_energy = 0.0;  // energy carried out of the domain by removed particles

  // Sleeping (SleepOptions): scratch of the checks, and the sleeper count at the last re-balance.
  std::vector<std::uint8_t> moving;
  std::vector<detail::Index> fixed_particles;  // storage indices of prescribed-motion particles (rebuild)
  std::size_t asleep_count = 0, asleep_at_prepare = 0;
  double wake_distance = 0.0;
  PhaseTimes phase;

  Impl(Scene s, SimulationOptions o);
  void update_sleep();
  void wake_all();
  void rebuild();
  void note_leaving();
  void evaluate_forces();
  void note_overlap_peak();
  std::int32_t deepest_wall(detail::Index i) const;
  void advance();
  // The closing half kick of a step is deferred into the next step's opening kick unless a
  // check needs whole-step velocities; kick_pending says it is owed. Outside run() it never is.
  bool kick_pending = false;
  void close_kick();
  void synchronize();  // pays an owed half kick
  double driven_power() const;
  double gravity_potential() const;
  double gravity_potential_min() const;
  void check_kinetic_energy();
  Diagnostics diagnostics_now() const;
  [[noreturn]] void fail(Diagnosis d);
};

}  // namespace recoat
