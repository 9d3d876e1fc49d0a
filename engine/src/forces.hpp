#pragma once
// Force evaluation over the neighbour lists: the hot path. Kernels are instantiated per law
// combination (contact/law.hpp) and run over contiguous index chunks, one per thread; pair
// forces on j go to per-thread buffers that are summed in thread order, so a run is bitwise
// reproducible for a fixed thread count.
#include <cstdint>
#include <vector>

#include "contact/law.hpp"
#include "neighbors/contact_history.hpp"
#include "particle_store.hpp"
#include "periodic_box.hpp"
#include "recoat/scene.hpp"

namespace recoat::detail {

struct WallState {
  Wall wall;                   // shape at its current position
  Vec3 force = Vec3::Zero();   // force exerted on the wall by the particles, last evaluation
  double travel_since_build = 0.0;
};

struct ForceTally {
  std::uint64_t contacts_pp = 0, contacts_pw = 0;
  double max_rel_overlap = 0.0;
  Index worst_i = 0, worst_j = 0;  // storage index of the pair (worst_j = worst_i for walls)
  bool worst_is_wall = false;
  double u_elastic = 0.0, u_adhesive = 0.0;  // energy pass only

  void merge(const ForceTally& o) {
    contacts_pp += o.contacts_pp;
    contacts_pw += o.contacts_pw;
    u_elastic += o.u_elastic;
    u_adhesive += o.u_adhesive;
    if (o.max_rel_overlap > max_rel_overlap) {
      max_rel_overlap = o.max_rel_overlap;
      worst_i = o.worst_i;
      worst_j = o.worst_j;
      worst_is_wall = o.worst_is_wall;
    }
  }
};

// The viscous rolling law damps spin at the rate D_i / I_i (D_i: the sum over particle i's
// contacts of their coefficients c = eta_R F_N R_eff), which an explicit kick only follows while
// dt D_i / I_i stays below ~1: at eta_R = 2e-4 s a small particle under the blade's load passes
// that and spins up (the study's rolling runs stopped on the energy guard). So the law runs in two
// passes: the kernels store each contact's c and normal and sum D_i; viscous_rolling_moments() then
// applies each contact's moment with c / (1 + dt (D_i / I_i + D_j / I_j)). Row by row that keeps
// dt times the damping's largest rate below 2 (Gershgorin), at any eta_R, and equals the explicit
// law to first order where dt D / I is small. Each contact's moments stay equal and opposite and
// act on the relative spin alone: angular momentum is exact and a rigidly turning cluster is
// not braked.
struct ViscousRollingScratch {
  std::vector<double> damping_sum;              // D_i [N m s], by storage index
  std::vector<double> pair_c;                   // c of each pair-list entry; 0: not in contact
  std::vector<Vec3> pair_n;                     // its normal, from i to j
  std::vector<std::vector<double>> wall_c;      // per wall, per list entry
  std::vector<std::vector<Vec3>> wall_n;
};

struct ForceField {
  const PeriodicBox* box = nullptr;
  ResolvedLaw pair_law;
  std::vector<ResolvedLaw> wall_laws;  // one per wall
  int threads = 1;

  // Work split, set by prepare() after every neighbour-list build. Thread t owns particles
  // [first[t], first[t+1]), balanced by estimated cost (pairs, contacts, wall entries), and
  // computes their wall contacts too. Storage is cell-sorted, so the partners j of its pairs
  // lie in its own range, in a short band just past it (j > i) or, for the last slab's pairs
  // across the wrap of a periodic slowest axis (j < i), in the first slab: forces on those go
  // to the thread's spill buffers, f_spill for [first[t+1], spill_end[t]) and f_low from
  // low_begin[t] (below first[t]), added in thread order after the pair loop. Every sum is
  // thus in a fixed order: bitwise reproducible per thread count.
  std::vector<std::size_t> first, spill_end, low_begin;
  std::vector<std::vector<Vec3>> f_spill, t_spill, f_low, t_low;
  std::vector<std::vector<double>> d_spill, d_low;  // the damping sums' spill bands
  // Thread t's bands, all zero: `high` entries past its range, `low` below it (prepare(), and
  // restore_state() from a checkpoint's split).
  void size_bands(std::size_t threads_planned);
  void size_bands_of(std::size_t t, std::size_t high, std::size_t low);
  ViscousRollingScratch viscous_rolling;  // rebuilt by every compute() with a viscous rolling law
  // asleep (may be null): sleepers and their pairs with sleepers cost next to nothing.
  void prepare(const PairList& pairs, const std::vector<WallList>& wall_lists, std::size_t n,
               const std::vector<std::uint8_t>* asleep = nullptr);
  std::vector<ForceTally> tallies_;             // per-thread scratch, reused every step
  std::vector<std::vector<Vec3>> wall_force_;

  // Interaction forces and moments added into p.f / p.t, which must be zero on entry (the
  // integrator clears them as it uses them); advances contact history.
  ForceTally compute(ParticleStore& p, PairList& pairs, std::vector<WallList>& wall_lists,
                     std::vector<WallState>& walls, double dt);
  // Elastic and adhesive potential energy, contact counts and overlaps; changes nothing.
  ForceTally energy(const ParticleStore& p, const PairList& pairs, const std::vector<WallList>& wall_lists,
                    const std::vector<WallState>& walls) const;
};

}  // namespace recoat::detail
