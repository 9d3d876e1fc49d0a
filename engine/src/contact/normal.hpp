#pragma once
// [3] Linear spring-dashpot normal contact with optional tension cut-off.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "recoat/contact_law.hpp"

namespace recoat::detail {

// Damping ratio zeta = |ln e| / sqrt(ln^2 e + pi^2), with zeta = 1 (critical) for e = 0.
inline double damping_ratio(double restitution) {
  if (restitution <= 0.0) return 1.0;
  const double l = std::log(restitution);
  return std::abs(l) / std::sqrt(l * l + std::numbers::pi * std::numbers::pi);
}

struct NormalLaw {
  double k = 0.0;               // k_N [N/m]
  double damping_factor = 0.0;  // 2 zeta sqrt(k_N): d_N = damping_factor * sqrt(m_eff)
  bool cutoff = true;

  explicit NormalLaw(const NormalModel& m = {})
      : k(m.stiffness), damping_factor(2.0 * damping_ratio(m.restitution) * std::sqrt(m.stiffness)),
        cutoff(m.tension_cutoff) {}

  [[gnu::always_inline]] double damping(double m_eff) const { return damping_factor * std::sqrt(m_eff); }
  [[gnu::always_inline]] double damping_from_root(double sqrt_m_eff) const { return damping_factor * sqrt_m_eff; }
  // Repulsive magnitude F_N,rep for overlap delta > 0 and approach speed vn.
  [[gnu::always_inline]] double force(double delta, double vn, double d) const {
    const double fn = k * delta + d * vn;
    return cutoff ? std::max(0.0, fn) : fn;
  }
  double energy(double delta) const { return 0.5 * k * delta * delta; }
};

}  // namespace recoat::detail
