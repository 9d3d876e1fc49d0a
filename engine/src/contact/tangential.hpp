#pragma once
// [4] Tangential contact: linear spring with history, Coulomb limit mu * F_N,rep
// (contact normal force after the cut-off; adhesion does not enter, docs/model.md Q9).
#include "contact/coulomb_spring.hpp"
#include "recoat/contact_law.hpp"

namespace recoat::detail {

struct TangentialLaw {
  double k = 0.0;   // k_T [N/m]
  double inv_k = 0.0;
  double mu = 0.0;
  bool always_increment = false;

  TangentialLaw() = default;
  TangentialLaw(const TangentialModel& m, double k_normal)
      : k(m.stiffness_ratio * k_normal), inv_k(k > 0.0 ? 1.0 / k : 0.0), mu(m.friction),
        always_increment(m.slip_history == SlipHistory::always_increment) {}

  bool active() const { return mu > 0.0; }
  // vt: tangential relative velocity at the contact point; d_T = d_N (docs/model.md section 4).
  [[gnu::always_inline]] Vec3 force(SpringState s, const Vec3& n, const Vec3& vt, double fn_rep, double d, double dt) const {
    return coulomb_spring(s, n, vt, k, inv_k, d, mu * fn_rep, dt, always_increment);
  }
  double energy(const Vec3& xi) const { return 0.5 * k * xi.squaredNorm(); }
};

}  // namespace recoat::detail
