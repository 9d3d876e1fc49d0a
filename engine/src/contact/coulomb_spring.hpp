#pragma once
// The stick-slip spring shared by tangential contact [4] and rolling resistance [5b]: a
// history vector xi in the tangent plane, a dashpot, and a Coulomb cap on the force.
#include <cmath>
#include <cstdint>

#include "recoat/vec.hpp"

namespace recoat::detail {

struct SpringState {
  Vec3* xi;            // spring elongation [m], rotated with the contact
  std::uint8_t* stick; // 1 if the last step ended in stick (new contacts start in stick)
};

// Advances the spring by one step for relative velocity `vel` (in the tangent plane of n) and
// returns the force on particle i. cap = mu * F_N,rep; inv_k = 1 / k (a multiply is cheaper).
[[gnu::always_inline]] inline Vec3 coulomb_spring(SpringState s, const Vec3& n, const Vec3& vel, double k, double inv_k,
                                                  double damping, double cap, double dt, bool always_increment) {
  Vec3& xi = *s.xi;
  const double old2 = xi.squaredNorm();
  if (old2 > 0.0) {
    // Rotate into the new tangent plane by projection, keeping the spring's length: scale by
    // sqrt(old2 / new2) = (1 - q)^(-1/2), q = (n.xi)^2 / old2 (|n| = 1).
    const double pn = n.dot(xi);
    xi -= pn * n;
    const double e = pn * pn;
    if (e <= 1e-4 * old2) {
      // A contact turns little in one step: the series to q^3 is exact to 3e-17 for q <= 1e-4,
      // and one division replaces two roots and a division.
      const double q = e / old2;
      xi *= 1.0 + q * (0.5 + q * (0.375 + q * 0.3125));
    } else {
      const double new2 = xi.squaredNorm();
      if (new2 > 1e-28) xi *= std::sqrt(old2) * (1.0 / std::sqrt(new2));
    }
  }
  if (*s.stick || always_increment) xi += dt * vel;
  Vec3 force = -k * xi - damping * vel;
  const double f2 = force.squaredNorm();
  if (f2 <= cap * cap) {
    *s.stick = 1;
  } else {
    *s.stick = 0;
    force *= cap / std::sqrt(f2);
    xi = -(force + damping * vel) * inv_k;  // the spring that matches the capped force
  }
  return force;
}

}  // namespace recoat::detail
