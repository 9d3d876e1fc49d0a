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

// [14.1] M_i = -eta_R |F_N,rep| R_eff (w_i - w_j)_perp; M_j = -M_i.
[[gnu::always_inline]] inline Vec3 viscous_rolling_moment(const RollingParams& p, const Vec3& n, const Vec3& dw, double fn_rep,
                                   double r_eff) {
  const Vec3 perp = dw - n.dot(dw) * n;
  return -p.eta * fn_rep * r_eff * perp;
}

// The damping coefficient of that moment, eta_R |F_N,rep| R_eff [N m s] (forces.hpp: the spin
// kick treats it implicitly).
[[gnu::always_inline]] inline double viscous_rolling_damping(const RollingParams& p, double fn_rep, double r_eff) {
  return p.eta * fn_rep * r_eff;
}

// [5b] Spring with history on the rolling velocity v_R = r_roll (w_j - w_i) x n, force capped at
// mu_R F_N,rep, moment M_i = r_roll (F_R x n); M_j = -M_i.
[[gnu::always_inline]] inline Vec3 spring_rolling_moment(const RollingParams& p, SpringState s, const Vec3& n, const Vec3& dw,
                                  double fn_rep, double r_roll, double d, double dt) {
  const Vec3 v_roll = -r_roll * dw.cross(n);
  const Vec3 f_roll = coulomb_spring(s, n, v_roll, p.k, p.inv_k, d, p.mu * fn_rep, dt, p.always_increment);
  return r_roll * f_roll.cross(n);
}

}  // namespace recoat::detail
