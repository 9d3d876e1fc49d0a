#pragma once
// [5] Rolling resistance. dw is the relative angular velocity w_i - w_j (w_i for a wall).
#include "contact/coulomb_spring.hpp"
#include "recoat/contact_law.hpp"

namespace recoat::detail {

struct RollingParams {
  double eta = 0.0;  // viscous: eta_R [s]
  double mu = 0.0;   // spring: mu_R [-]
  double k = 0.0;    // spring: k_R [N/m]
  double inv_k = 0.0;
  bool always_increment = false;
};

// [14.1] M_i = -c (w_i - w_j)_perp, M_j = -M_i, with the damping coefficient c = eta_R |F_N,rep|
// R_eff [N m s], applied as c / (1 + dt (D_i / I_i + D_j / I_j)) (forces.hpp: why).
[[gnu::always_inline]] inline double viscous_rolling_damping(const RollingParams& p, double fn_rep, double r_eff) {
  return p.eta * fn_rep * r_eff;
}

// rate_i = D_i / I_i: the spin damping rate of body i from all its contacts (0 for a wall).
inline double stable_rolling_damping(double c, double dt, double rate_i, double rate_j) {
  return c / (1.0 + dt * (rate_i + rate_j));
}

inline Vec3 viscous_rolling_moment(double c, const Vec3& n, const Vec3& dw) { return -c * (dw - n.dot(dw) * n); }

// [5b] Spring with history on the rolling velocity v_R = r_roll (w_j - w_i) x n, force capped at
// mu_R F_N,rep, moment M_i = r_roll (F_R x n); M_j = -M_i.
[[gnu::always_inline]] inline Vec3 spring_rolling_moment(const RollingParams& p, SpringState s, const Vec3& n, const Vec3& dw,
                                  double fn_rep, double r_roll, double d, double dt) {
  const Vec3 v_roll = -r_roll * dw.cross(n);
  const Vec3 f_roll = coulomb_spring(s, n, v_roll, p.k, p.inv_k, d, p.mu * fn_rep, dt, p.always_increment);
  return r_roll * f_roll.cross(n);
}

}  // namespace recoat::detail
