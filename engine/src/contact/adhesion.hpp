#pragma once
// [6.1] van der Waals / DMT adhesion, acting at a distance with no history:
//   F_A = F_po = 4 pi gamma R_eff          for g <= g0 (all overlaps included),
//   F_A = A R_eff / (6 g^2)                for g0 < g < g*,
//   F_A = 0                                for g >= g*,
// with g0 = sqrt(A / (24 pi gamma)) (independent of radius) and g* = g0 / sqrt(c_FPO).
#include <cmath>
#include <numbers>

#include "recoat/contact_law.hpp"

namespace recoat::detail {

struct AdhesionLaw {
  double four_pi_gamma = 0.0;  // F_po / R_eff [N/m]
  double a6 = 0.0;             // A / 6 [J]
  double g0 = 0.0, gstar = 0.0;

  AdhesionLaw() = default;
  explicit AdhesionLaw(const AdhesionModel& m) {
    if (m.surface_energy <= 0.0) return;
    four_pi_gamma = 4.0 * std::numbers::pi * m.surface_energy;
    a6 = m.hamaker / 6.0;
    g0 = std::sqrt(m.hamaker / (24.0 * std::numbers::pi * m.surface_energy));
    gstar = g0 / std::sqrt(m.cutoff_force_fraction);
  }
  bool active() const { return four_pi_gamma > 0.0; }
  double reach() const { return gstar; }

  // Attractive magnitude, acting on i along +n (towards j).
  [[gnu::always_inline]] double force(double gap, double r_eff) const {
    if (gap <= g0) return four_pi_gamma * r_eff;
    if (gap < gstar) return a6 * r_eff / (gap * gap);
    return 0.0;
  }
  // U(g) = -integral_g^{g*} F_A dg' (docs/model.md Q17); <= 0.
  double energy(double gap, double r_eff) const {
    if (gap >= gstar) return 0.0;
    if (gap > g0) return -a6 * r_eff * (1.0 / gap - 1.0 / gstar);
    return -a6 * r_eff * (1.0 / g0 - 1.0 / gstar) - four_pi_gamma * r_eff * (g0 - gap);
  }
};

}  // namespace recoat::detail
