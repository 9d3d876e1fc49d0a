#include "forces.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

#include "walls/wall_geometry.hpp"

namespace recoat::detail {
namespace {

template <bool T, RollingLaw R>
constexpr bool kHasHistory = T || R == RollingLaw::spring;

inline void note_overlap(ForceTally& tally, double rel, Index i, Index j, bool wall) {
  if (rel > tally.max_rel_overlap) {
    tally.max_rel_overlap = rel;
    tally.worst_i = i;
    tally.worst_j = j;
    tally.worst_is_wall = wall;
  }
}

// Where forces on partners j outside a thread's own range [i0, spill_begin) go: the band past
// the range (from spill_begin) or the band below it (from low_begin); null when there is none.
struct SpillBands {
  Vec3 *f_high = nullptr, *t_high = nullptr;
  double* d_high = nullptr;  // the viscous rolling law's damping sums (ViscousRollingScratch)
  std::size_t spill_begin = 0;
  Vec3 *f_low = nullptr, *t_low = nullptr;
  double* d_low = nullptr;
  std::size_t low_begin = 0;
};

// Particle-particle forces for storage indices [i0, i1). Forces on i accumulate locally; those
// on j go to f/t (and dmp, the viscous rolling law's damping sums) if i0 <= j < spill_begin,
// else to the spill bands. The viscous law's moments come later (viscous_rolling_moments): here
// each contact's coefficient and normal go to pc/pn.
template <bool T, RollingLaw R, bool A>
void pair_kernel(const ResolvedLaw& law, const ParticleStore& p, PairList& list, const PeriodicBox& box,
                 double dt, std::size_t i0, std::size_t i1, Vec3* f, Vec3* tq, double* dmp, double* pc, Vec3* pn,
                 const SpillBands& bands, ForceTally& out) {
  ForceTally tally;  // local: threads' tallies must not share cache lines in the hot loop
  const Vec3* x = p.x.data();
  const Vec3* v = p.v.data();
  const Vec3* w = p.w.data();
  const double* radius = p.radius.data();
  const double* inv_r = p.inv_radius.data();
  const std::uint8_t* asleep = p.asleep.data();
  ContactHistory& h = list.history;
  const std::size_t spill_begin = bands.spill_begin, low_begin = bands.low_begin;
  Vec3* const fs = bands.f_high ? bands.f_high - spill_begin : nullptr;  // fs[j] valid for j >= spill_begin
  Vec3* const ts = bands.t_high ? bands.t_high - spill_begin : nullptr;
  Vec3* const fl = bands.f_low ? bands.f_low - low_begin : nullptr;  // fl[j] valid for low_begin <= j < i0
  Vec3* const tl = bands.t_low ? bands.t_low - low_begin : nullptr;
  double* const ds = bands.d_high ? bands.d_high - spill_begin : nullptr;
  double* const dl = bands.d_low ? bands.d_low - low_begin : nullptr;
  for (std::size_t i = i0; i < i1; ++i) {
    const Vec3 xi = x[i];
    const double ri = radius[i];
    const bool i_asleep = asleep[i];
    Vec3 fi = Vec3::Zero(), ti = Vec3::Zero();
    for (Index k = list.start[i]; k < list.start[i + 1]; ++k) {
      const Index j = list.j[k];
      if (i_asleep && asleep[j]) continue;  // two sleepers: at rest, history frozen
      Vec3* const fj = j < spill_begin ? (j >= i0 ? f : fl) + j : fs + j;
      Vec3* const tj = j < spill_begin ? (j >= i0 ? tq : tl) + j : ts + j;
      Vec3 d = x[j] - xi;
      if (list.image[k] != PeriodicBox::kNoShift) d += box.shift[list.image[k]];
      const double r2 = d.squaredNorm();
      const double sum_r = ri + radius[j];
      double reach = sum_r;
      if constexpr (A) reach += law.adhesion.gstar;
      if (r2 >= reach * reach) {
        if constexpr (kHasHistory<T, R>) if (h.touching[k]) h.clear(k);
        continue;
      }
      const double r = std::sqrt(r2);
      const Vec3 n = d * (1.0 / r);
      const double g = r - sum_r;
      Vec3 fij = Vec3::Zero();
      if constexpr (A) fij = law.adhesion.force(g, list.r_eff[k]) * n;
      if (g < 0.0) {
        const double delta = -g;
        ++tally.contacts_pp;
        note_overlap(tally, delta * std::max(inv_r[i], inv_r[j]), static_cast<Index>(i), j, false);
        const double damp = law.normal.damping_from_root(list.sqrt_m_eff[k]);
        const double arm_i = ri + 0.5 * g, arm_j = radius[j] + 0.5 * g;
        const Vec3 vrel = v[i] - v[j] + (arm_i * w[i] + arm_j * w[j]).cross(n);
        const double vn = vrel.dot(n);
        const double fn = law.normal.force(delta, vn, damp);
        fij -= fn * n;
        const double fn_pos = std::max(fn, 0.0);
        if constexpr (T) {
          const Vec3 vt = vrel - vn * n;
          const Vec3 ft = law.tangential.force({&h.xi_t[k], &h.stick_t[k]}, n, vt, fn_pos, damp, dt);
          fij += ft;
          const Vec3 nxf = n.cross(ft);
          ti += arm_i * nxf;
          *tj += arm_j * nxf;
        }
        if constexpr (R == RollingLaw::viscous) {
          const double c = viscous_rolling_damping(law.rolling, fn_pos, list.r_eff[k]);
          pc[k] = c;
          pn[k] = n;
          dmp[i] += c;
          *(j < spill_begin ? (j >= i0 ? dmp : dl) + j : ds + j) += c;
        }
        if constexpr (R == RollingLaw::spring) {
          const double r_roll = arm_i * arm_j / (sum_r + g);
          const Vec3 m = spring_rolling_moment(law.rolling, {&h.xi_r[k], &h.stick_r[k]}, n, w[i] - w[j],
                                               fn_pos, r_roll, damp, dt);
          ti += m;
          *tj -= m;
        }
        if constexpr (kHasHistory<T, R>) h.touching[k] = 1;
      } else {
        if constexpr (kHasHistory<T, R>) if (h.touching[k]) h.clear(k);
      }
      fi += fij;
      *fj -= fij;
    }
    f[i] += fi;
    tq[i] += ti;
  }
  out.merge(tally);
}

// Particle-wall forces for entries [k0, k1) of one wall's list; each particle appears once,
// so forces go straight into p.f / p.t.
template <bool T, RollingLaw R, bool A, class Shape>
void wall_kernel(const ResolvedLaw& law, ParticleStore& p, WallList& list, const Wall& wall, const Shape& shape,
                 double dt, std::size_t k0, std::size_t k1, double* dmp, double* wc, Vec3* wn, Vec3& wall_force_out,
                 ForceTally& out) {
  ForceTally tally;
  Vec3 wall_force = Vec3::Zero();
  ContactHistory& h = list.history;
  for (std::size_t k = k0; k < k1; ++k) {
    const Index i = list.particle[k];
    if (p.asleep[i]) continue;  // near a static wall only (a moving one wakes it)
    const WallPoint wp = closest_point(shape, p.x[i]);
    const double ri = p.radius[i];
    const double g = wp.dist - ri;
    double reach = 0.0;
    if constexpr (A) reach = law.adhesion.gstar;
    if (g >= reach) {
      if constexpr (kHasHistory<T, R>) if (h.touching[k]) h.clear(k);
      continue;
    }
    const Vec3& n = wp.n;
    Vec3 fi = Vec3::Zero(), ti = Vec3::Zero();
    if constexpr (A) fi = law.adhesion.force(g, ri) * n;
    if (g < 0.0) {
      const double delta = -g;
      ++tally.contacts_pw;
      note_overlap(tally, delta * p.inv_radius[i], i, i, true);
      const double damp = law.normal.damping(p.mass[i]);
      const double arm = ri + g;
      const Vec3 vrel = p.v[i] + arm * p.w[i].cross(n) - wall.velocity;
      const double vn = vrel.dot(n);
      const double fn = law.normal.force(delta, vn, damp);
      fi -= fn * n;
      const double fn_pos = std::max(fn, 0.0);
      if constexpr (T) {
        const Vec3 vt = vrel - vn * n;
        const Vec3 ft = law.tangential.force({&h.xi_t[k], &h.stick_t[k]}, n, vt, fn_pos, damp, dt);
        fi += ft;
        ti += arm * n.cross(ft);
      }
      if constexpr (R == RollingLaw::viscous) {
        const double c = viscous_rolling_damping(law.rolling, fn_pos, ri);
        wc[k] = c;
        wn[k] = n;
        dmp[i] += c;
      }
      if constexpr (R == RollingLaw::spring)
        ti += spring_rolling_moment(law.rolling, {&h.xi_r[k], &h.stick_r[k]}, n, p.w[i], fn_pos, arm, damp, dt);
      if constexpr (kHasHistory<T, R>) h.touching[k] = 1;
    } else {
      if constexpr (kHasHistory<T, R>) if (h.touching[k]) h.clear(k);
    }
    p.f[i] += fi;
    p.t[i] += ti;
    wall_force -= fi;
  }
  out.merge(tally);
  wall_force_out += wall_force;
}

inline std::size_t chunk_begin(std::size_t n, int tid, int nt) { return n * tid / nt; }

// The viscous rolling law's second pass (forces.hpp): every stored contact's moment, with its
// coefficient reduced by both bodies' damping rates. Serial, in list order: each pair writes two
// particles, and the pass is short next to the kernels.
void viscous_rolling_moments(ParticleStore& p, const PairList& pairs, const std::vector<WallList>& wall_lists,
                             const ViscousRollingScratch& s, double dt) {
  const std::size_t n = p.size();
  const double* d = s.damping_sum.data();
  const double* inv_i = p.inv_inertia.data();
  // A body whose spin does not respond (fixed, asleep) damps nothing of its own, as a wall.
  auto rate = [&](Index i) { return p.fixed[i] || p.asleep[i] ? 0.0 : d[i] * inv_i[i]; };
  for (std::size_t i = 0; i < n && !s.pair_c.empty(); ++i) {
    const double rate_i = rate(static_cast<Index>(i));
    for (Index k = pairs.start[i]; k < pairs.start[i + 1]; ++k) {
      if (s.pair_c[k] == 0.0) continue;
      const Index j = pairs.j[k];
      const double c = stable_rolling_damping(s.pair_c[k], dt, rate_i, rate(j));
      const Vec3 m = viscous_rolling_moment(c, s.pair_n[k], p.w[i] - p.w[j]);
      p.t[i] += m;
      p.t[j] -= m;
    }
  }
  for (std::size_t w = 0; w < wall_lists.size(); ++w) {
    if (s.wall_c[w].empty()) continue;
    const auto& list = wall_lists[w].particle;
    for (std::size_t k = 0; k < list.size(); ++k) {
      if (s.wall_c[w][k] == 0.0) continue;
      const Index i = list[k];
      const double c = stable_rolling_damping(s.wall_c[w][k], dt, rate(i), 0.0);
      p.t[i] += viscous_rolling_moment(c, s.wall_n[w][k], p.w[i]);
    }
  }
}

}  // namespace

void ForceField::size_bands(std::size_t nt) {
  f_spill.resize(nt), t_spill.resize(nt), d_spill.resize(nt);
  f_low.resize(nt), t_low.resize(nt), d_low.resize(nt);
}

void ForceField::size_bands_of(std::size_t t, std::size_t high, std::size_t low) {
  f_spill[t].assign(high, Vec3::Zero());
  t_spill[t].assign(high, Vec3::Zero());
  d_spill[t].assign(high, 0.0);
  f_low[t].assign(low, Vec3::Zero());
  t_low[t].assign(low, Vec3::Zero());
  d_low[t].assign(low, 0.0);
}

void ForceField::prepare(const PairList& pairs, const std::vector<WallList>& wall_lists, std::size_t n,
                         const std::vector<std::uint8_t>* asleep) {
  const int nt = std::max(1, threads);
  first.assign(nt + 1, n);
  spill_end.assign(nt, n);
  // Cost of particle i ~ kOwn + its pairs + kContact more for each pair in contact (known from
  // the carried-over history; without history every pair counts alike) + kWall per wall entry.
  // Rough weights: on this 2-vCPU VM per-thread kernel times vary too much from run to run to
  // fit them better (bench/README.md).
  constexpr double kOwn = 2.0, kContact = 4.0, kSkipped = 0.1, kWall = 3.0;
  std::vector<double> cost(n + 1, 0.0);
  for (const auto& list : wall_lists)
    for (std::size_t k = 0; k < list.size(); ++k)
      if (!(asleep && (*asleep)[list.particle[k]])) cost[list.particle[k] + 1] += kWall;
  const auto& touching = pairs.history.touching;
  const bool known = pairs.history.tangential || pairs.history.rolling;
  const std::uint8_t* zz = asleep ? asleep->data() : nullptr;
  for (std::size_t i = 0; i < n; ++i) {
    double c = kOwn;
    for (Index k = pairs.start[i]; k < pairs.start[i + 1]; ++k) {
      if (zz && zz[i] && zz[pairs.j[k]]) c += kSkipped;
      else c += 1.0 + (known ? kContact * touching[k] : 0.0);
    }
    cost[i + 1] += cost[i] + c;  // cost[i + 1] holds i's wall entries
  }
  first[0] = 0;
  for (int t = 1; t < nt; ++t) {
    const double target = cost[n] * t / nt;
    first[t] = static_cast<std::size_t>(std::lower_bound(cost.begin() + first[t - 1], cost.end(), target) - cost.begin());
    first[t] = std::min(first[t], n);
  }
  size_bands(nt);
  low_begin.assign(nt, 0);
  for (int t = 0; t < nt; ++t) {
    std::size_t end = first[t + 1], low = first[t], low_end = 0;
    for (std::size_t k = pairs.start[first[t]]; k < pairs.start[first[t + 1]]; ++k) {
      const std::size_t j = pairs.j[k];
      end = std::max(end, j + 1);
      if (j < first[t]) low = std::min(low, j), low_end = std::max(low_end, j + 1);
    }
    low_end = std::max(low_end, low);
    spill_end[t] = end;
    low_begin[t] = low;
    size_bands_of(t, end - first[t + 1], low_end - low);
  }
}

ForceTally ForceField::compute(ParticleStore& p, PairList& pairs, std::vector<WallList>& wall_lists,
                               std::vector<WallState>& walls, double dt) {
  const std::size_t n = p.size();
  if (first.size() != static_cast<std::size_t>(threads) + 1 || first.back() != n) prepare(pairs, wall_lists, n);
  tallies_.assign(threads, ForceTally{});
  wall_force_.resize(threads);
  for (auto& wf : wall_force_) wf.assign(walls.size(), Vec3::Zero());
  auto& tallies = tallies_;
  auto& wall_force = wall_force_;
  int used = 1;
  bool viscous = pair_law.rolling_law == RollingLaw::viscous;
  for (const auto& wl : wall_laws) viscous = viscous || wl.rolling_law == RollingLaw::viscous;
  ViscousRollingScratch& vs = viscous_rolling;
  double* dmp = nullptr;
  if (viscous) {
    vs.damping_sum.assign(n, 0.0);
    const bool pair_viscous = pair_law.rolling_law == RollingLaw::viscous;
    vs.pair_c.assign(pair_viscous ? pairs.j.size() : 0, 0.0);
    vs.pair_n.resize(vs.pair_c.size());
    vs.wall_c.resize(walls.size());
    vs.wall_n.resize(walls.size());
    for (std::size_t w = 0; w < walls.size(); ++w) {
      const bool on = wall_laws[w].rolling_law == RollingLaw::viscous;
      vs.wall_c[w].assign(on ? wall_lists[w].size() : 0, 0.0);
      vs.wall_n[w].resize(vs.wall_c[w].size());
    }
    dmp = vs.damping_sum.data();
  }
  double* const pc = viscous ? vs.pair_c.data() : nullptr;
  Vec3* const pn = viscous ? vs.pair_n.data() : nullptr;

#pragma omp parallel num_threads(threads)
  {
    const int nt = omp_get_num_threads(), tid = omp_get_thread_num();
    if (tid == 0) used = nt;
    ForceTally& tally = tallies[tid];
    if (nt == threads) {
      const std::size_t i0 = first[tid], i1 = first[tid + 1];
      for (auto* buf : {&f_spill[tid], &t_spill[tid], &f_low[tid], &t_low[tid]})
        std::fill(buf->begin(), buf->end(), Vec3::Zero());
      if (viscous)
        for (auto* buf : {&d_spill[tid], &d_low[tid]}) std::fill(buf->begin(), buf->end(), 0.0);
      SpillBands bands;
      if (!f_spill[tid].empty()) bands.f_high = f_spill[tid].data(), bands.t_high = t_spill[tid].data();
      if (!f_low[tid].empty()) bands.f_low = f_low[tid].data(), bands.t_low = t_low[tid].data();
      if (viscous && !d_spill[tid].empty()) bands.d_high = d_spill[tid].data();
      if (viscous && !d_low[tid].empty()) bands.d_low = d_low[tid].data();
      bands.spill_begin = i1;
      bands.low_begin = low_begin[tid];
      dispatch(pair_law, [&]<bool T, RollingLaw R, bool A>() {
        pair_kernel<T, R, A>(pair_law, p, pairs, *box, dt, i0, i1, p.f.data(), p.t.data(), dmp, pc, pn, bands, tally);
      });
#pragma omp barrier
      // Add the other threads' bands that reach into this range, in thread order: the band
      // past an earlier thread's range, the band below a later one's.
      for (int s = 0; s < nt; ++s) {
        if (s == tid) continue;
        const bool earlier = s < tid;
        const std::size_t from = earlier ? first[s + 1] : low_begin[s];
        const auto& fb = earlier ? f_spill[s] : f_low[s];
        const auto& tb = earlier ? t_spill[s] : t_low[s];
        const std::size_t b = std::max(from, i0), e = std::min(from + fb.size(), i1);
        for (std::size_t i = b; i < e; ++i) {
          p.f[i] += fb[i - from];
          p.t[i] += tb[i - from];
        }
        if (viscous) {
          const auto& db = earlier ? d_spill[s] : d_low[s];
          for (std::size_t i = b; i < e; ++i) dmp[i] += db[i - from];
        }
      }
    } else if (tid == 0) {  // the runtime gave fewer threads than planned: run serially
      std::fill(p.f.begin(), p.f.end(), Vec3::Zero());
      std::fill(p.t.begin(), p.t.end(), Vec3::Zero());
      dispatch(pair_law, [&]<bool T, RollingLaw R, bool A>() {
        SpillBands none;
        none.spill_begin = n;
        pair_kernel<T, R, A>(pair_law, p, pairs, *box, dt, 0, n, p.f.data(), p.t.data(), dmp, pc, pn, none, tally);
      });
    }
    // Wall lists are in storage order: each thread takes the entries of the particles it owns,
    // so no two threads write one particle and no barrier is needed between walls.
    const bool owned = nt == threads;
    if (!owned) {
#pragma omp barrier
    }
    for (std::size_t w = 0; w < walls.size(); ++w) {
      const auto& list = wall_lists[w].particle;
      std::size_t k0 = chunk_begin(list.size(), tid, nt), k1 = chunk_begin(list.size(), tid + 1, nt);
      if (owned) {
        k0 = std::lower_bound(list.begin(), list.end(), first[tid]) - list.begin();
        k1 = std::lower_bound(list.begin() + k0, list.end(), first[tid + 1]) - list.begin();
      }
      std::visit(
          [&](const auto& shape) {
            dispatch(wall_laws[w], [&]<bool T, RollingLaw R, bool A>() {
              wall_kernel<T, R, A>(wall_laws[w], p, wall_lists[w], walls[w].wall, shape, dt, k0, k1, dmp,
                                   viscous ? vs.wall_c[w].data() : nullptr, viscous ? vs.wall_n[w].data() : nullptr,
                                   wall_force[tid][w], tally);
            });
          },
          walls[w].wall.shape);
      if (!owned) {
#pragma omp barrier
      }
    }
  }
  if (viscous) viscous_rolling_moments(p, pairs, wall_lists, vs, dt);
  ForceTally total;
  for (std::size_t w = 0; w < walls.size(); ++w) walls[w].force.setZero();
  for (int t = 0; t < used; ++t) {
    total.merge(tallies[t]);
    for (std::size_t w = 0; w < walls.size(); ++w) walls[w].force += wall_force[t][w];
  }
  return total;
}

ForceTally ForceField::energy(const ParticleStore& p, const PairList& pairs, const std::vector<WallList>& wall_lists,
                              const std::vector<WallState>& walls) const {
  const std::size_t n = p.size();
  std::vector<ForceTally> tallies(threads);
  int used = 1;
#pragma omp parallel num_threads(threads)
  {
    const int nt = omp_get_num_threads(), tid = omp_get_thread_num();
    if (tid == 0) used = nt;
    ForceTally tally;
    const ResolvedLaw& law = pair_law;
    const ContactHistory& h = pairs.history;
    for (std::size_t i = chunk_begin(n, tid, nt); i < chunk_begin(n, tid + 1, nt); ++i) {
      for (Index k = pairs.start[i]; k < pairs.start[i + 1]; ++k) {
        const Index j = pairs.j[k];
        Vec3 d = p.x[j] - p.x[i] + box->shift[pairs.image[k]];
        const double sum_r = p.radius[i] + p.radius[j];
        const double g = d.norm() - sum_r;
        if (law.adhesion.active()) tally.u_adhesive += law.adhesion.energy(g, p.radius[i] * p.radius[j] / sum_r);
        if (g >= 0.0) continue;
        ++tally.contacts_pp;
        note_overlap(tally, -g * std::max(p.inv_radius[i], p.inv_radius[j]), static_cast<Index>(i), j, false);
        tally.u_elastic += law.normal.energy(-g);
        if (h.tangential && h.touching[k]) tally.u_elastic += law.tangential.energy(h.xi_t[k]);
        if (h.rolling && h.touching[k]) tally.u_elastic += 0.5 * law.rolling.k * h.xi_r[k].squaredNorm();
      }
    }
    for (std::size_t w = 0; w < walls.size(); ++w) {
      const WallList& list = wall_lists[w];
      const ResolvedLaw& wl = wall_laws[w];
      for (std::size_t k = chunk_begin(list.size(), tid, nt); k < chunk_begin(list.size(), tid + 1, nt); ++k) {
        const Index i = list.particle[k];
        const double g = closest_point(walls[w].wall.shape, p.x[i]).dist - p.radius[i];
        if (wl.adhesion.active()) tally.u_adhesive += wl.adhesion.energy(g, p.radius[i]);
        if (g >= 0.0) continue;
        ++tally.contacts_pw;
        note_overlap(tally, -g * p.inv_radius[i], i, i, true);
        tally.u_elastic += wl.normal.energy(-g);
        if (list.history.tangential && list.history.touching[k])
          tally.u_elastic += wl.tangential.energy(list.history.xi_t[k]);
        if (list.history.rolling && list.history.touching[k])
          tally.u_elastic += 0.5 * wl.rolling.k * list.history.xi_r[k].squaredNorm();
      }
    }
    tallies[tid] = tally;
  }
  ForceTally total;
  for (int t = 0; t < used; ++t) total.merge(tallies[t]);
  return total;
}

}  // namespace recoat::detail
