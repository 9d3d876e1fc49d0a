#pragma once
// The reference force path: every pair of particles and every particle-wall pair, one thread,
// in id order, with contact history kept by particle ids; each sub-model the law switches on is
// called where it applies, with no neighbour lists, no thread split, no sleeping and no kernel
// instantiation per law. Slow (N^2) and plain on purpose: the fast kernels of forces.cpp are held
// to it (tests/engine/test_reference_forces.cpp), as OpenMM holds its platforms to Reference.
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "contact/law.hpp"
#include "forces.hpp"
#include "particle_store.hpp"
#include "periodic_box.hpp"

namespace recoat::detail {

class ReferenceForces {
 public:
  ReferenceForces(const PeriodicBox& box, ResolvedLaw pair_law, std::vector<ResolvedLaw> wall_laws)
      : box_(box), pair_law_(std::move(pair_law)), wall_laws_(std::move(wall_laws)) {}

  // Adds the interaction forces and moments into p.f / p.t (zero on entry), sets each wall's
  // force, advances the history; the tally as ForceField::compute gives it.
  ForceTally compute(ParticleStore& p, std::vector<WallState>& walls, double dt);

 private:
  struct History {
    Vec3 xi_t = Vec3::Zero(), xi_r = Vec3::Zero();
    std::uint8_t stick_t = 1, stick_r = 1;
  };
  PeriodicBox box_;
  ResolvedLaw pair_law_;
  std::vector<ResolvedLaw> wall_laws_;
  std::map<std::pair<std::uint64_t, std::uint64_t>, History> pair_history_;  // (smaller id, larger id)
  std::map<std::pair<std::size_t, std::uint64_t>, History> wall_history_;    // (wall, id)
};

}  // namespace recoat::detail
