#include "reference_forces.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "walls/wall_geometry.hpp"

namespace recoat::detail {
namespace {

// What one contact exerts on its first body, i: the force, the tangential force's lever vector
// n x F_T (the caller multiplies it by each body's arm) and the rolling moment (minus it on j).
struct ContactForces {
  Vec3 force = Vec3::Zero();
  Vec3 n_cross_ft = Vec3::Zero();
  Vec3 rolling_moment = Vec3::Zero();
  double rolling_damping = 0.0;  // the viscous law's c = eta_R F_N R_eff; its moment comes last
};

// A viscous rolling contact, kept for the law's second pass (forces.hpp).
struct ViscousContact {
  Index i, j;  // j == i: a wall
  double c;
  Vec3 n;
};

void note_overlap(ForceTally& tally, double rel, Index i, Index j, bool wall) {
  if (rel > tally.max_rel_overlap) {
    tally.max_rel_overlap = rel;
    tally.worst_i = i;
    tally.worst_j = j;
    tally.worst_is_wall = wall;
  }
}

}  // namespace

// The contact of body i with body j (or a wall) at unit normal n (from i towards j), gap g.
// r_eff: the adhesion's and viscous rolling's radius; r_roll: the rolling spring's lever;
// damp: the normal dashpot d_N; v_rel, dw: relative velocity at the contact and w_i - w_j.
static bool contact_forces(const ResolvedLaw& law, Vec3& xi_t, std::uint8_t& stick_t, Vec3& xi_r,
                           std::uint8_t& stick_r, const Vec3& n, double g, double r_eff, double r_roll, double damp,
                           const Vec3& v_rel, const Vec3& dw, double dt, ContactForces& out) {
  const double reach = law.adhesion_kernel ? law.adhesion.reach() : 0.0;
  if (g >= reach) return false;
  if (law.adhesion_kernel) out.force += law.adhesion.force(g, r_eff) * n;
  if (g >= 0.0) return false;  // adhesion alone: no contact, no history
  const double vn = v_rel.dot(n);
  const double fn = law.normal.force(-g, vn, damp);
  out.force -= fn * n;
  const double fn_rep = std::max(fn, 0.0);
  if (law.tangential.active()) {
    const Vec3 ft = law.tangential.force({&xi_t, &stick_t}, n, v_rel - vn * n, fn_rep, damp, dt);
    out.force += ft;
    out.n_cross_ft = n.cross(ft);
  }
  if (law.rolling_law == RollingLaw::viscous) out.rolling_damping = viscous_rolling_damping(law.rolling, fn_rep, r_eff);
  if (law.rolling_law == RollingLaw::spring)
    out.rolling_moment = spring_rolling_moment(law.rolling, {&xi_r, &stick_r}, n, dw, fn_rep, r_roll, damp, dt);
  return true;
}

ForceTally ReferenceForces::compute(ParticleStore& p, std::vector<WallState>& walls, double dt) {
  ForceTally tally;
  const std::size_t n = p.size();
  std::vector<Index> by_id(n);
  std::iota(by_id.begin(), by_id.end(), Index{0});
  std::sort(by_id.begin(), by_id.end(), [&](Index a, Index b) { return p.id[a] < p.id[b]; });
  std::vector<double> damping(n, 0.0);
  std::vector<ViscousContact> viscous;

  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b) {
      const Index i = by_id[a], j = by_id[b];
      Vec3 d = p.x[j] - p.x[i];
      d += box_.shift[box_.image_code(d)];  // the nearest periodic image of j
      const double r = d.norm(), sum_r = p.radius[i] + p.radius[j], g = r - sum_r;
      const auto key = std::make_pair(p.id[i], p.id[j]);
      History& h = pair_history_[key];
      const Vec3 nrm = d / r;
      const double arm_i = p.radius[i] + 0.5 * g, arm_j = p.radius[j] + 0.5 * g;
      const double r_eff = p.radius[i] * p.radius[j] / sum_r;
      const double damp = pair_law_.normal.damping_from_root(std::sqrt(p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j])));
      const Vec3 v_rel = p.v[i] - p.v[j] + (arm_i * p.w[i] + arm_j * p.w[j]).cross(nrm);
      ContactForces c;
      const bool touching = contact_forces(pair_law_, h.xi_t, h.stick_t, h.xi_r, h.stick_r, nrm, g, r_eff,
                                           arm_i * arm_j / (sum_r + g), damp, v_rel, p.w[i] - p.w[j], dt, c);
      if (!touching) pair_history_.erase(key);  // out of contact: the history is deleted
      if (g < 0.0) {
        ++tally.contacts_pp;
        note_overlap(tally, -g * std::max(p.inv_radius[i], p.inv_radius[j]), i, j, false);
      }
      p.f[i] += c.force;
      p.f[j] -= c.force;
      p.t[i] += arm_i * c.n_cross_ft + c.rolling_moment;
      p.t[j] += arm_j * c.n_cross_ft - c.rolling_moment;
      if (c.rolling_damping > 0.0) {
        damping[i] += c.rolling_damping;
        damping[j] += c.rolling_damping;
        viscous.push_back({i, j, c.rolling_damping, nrm});
      }
    }

  for (std::size_t w = 0; w < walls.size(); ++w) {
    walls[w].force.setZero();
    for (const Index i : by_id) {
      const WallPoint wp = std::visit([&](const auto& shape) { return closest_point(shape, p.x[i]); }, walls[w].wall.shape);
      const double ri = p.radius[i], g = wp.dist - ri, arm = ri + g;
      const auto key = std::make_pair(w, p.id[i]);
      History& h = wall_history_[key];
      const Vec3 v_rel = p.v[i] + arm * p.w[i].cross(wp.n) - walls[w].wall.velocity;
      ContactForces c;
      const bool touching = contact_forces(wall_laws_[w], h.xi_t, h.stick_t, h.xi_r, h.stick_r, wp.n, g, ri, arm,
                                           wall_laws_[w].normal.damping(p.mass[i]), v_rel, p.w[i], dt, c);
      if (!touching) wall_history_.erase(key);
      if (g < 0.0) {
        ++tally.contacts_pw;
        note_overlap(tally, -g * p.inv_radius[i], i, i, true);
      }
      p.f[i] += c.force;
      p.t[i] += arm * c.n_cross_ft + c.rolling_moment;
      if (c.rolling_damping > 0.0) {
        damping[i] += c.rolling_damping;
        viscous.push_back({i, i, c.rolling_damping, wp.n});
      }
      walls[w].force -= c.force;
    }
  }
  auto rate = [&](Index i) { return p.fixed[i] || p.asleep[i] ? 0.0 : damping[i] * p.inv_inertia[i]; };
  for (const ViscousContact& v : viscous) {
    const double rate_i = rate(v.i);
    if (v.j == v.i) {
      p.t[v.i] += viscous_rolling_moment(stable_rolling_damping(v.c, dt, rate_i, 0.0), v.n, p.w[v.i]);
    } else {
      const Vec3 m = viscous_rolling_moment(stable_rolling_damping(v.c, dt, rate_i, rate(v.j)), v.n, p.w[v.i] - p.w[v.j]);
      p.t[v.i] += m;
      p.t[v.j] -= m;
    }
  }
  return tally;
}

}  // namespace recoat::detail
