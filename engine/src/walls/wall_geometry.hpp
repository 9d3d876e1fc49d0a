#pragma once
// [8] Closest point of an analytic wall to a particle centre: n points from the centre to
// the closest point, dist is the (signed) distance to it; the gap is dist - R.
#include <cmath>
#include <variant>

#include "recoat/scene.hpp"

namespace recoat::detail {

struct WallPoint {
  Vec3 n;
  double dist;
};

inline WallPoint closest_point(const Plane& p, const Vec3& x) {
  return {-p.normal, (x - p.point).dot(p.normal)};
}

// Faces, edges and corners all by the clamped closest point; a centre inside the solid is
// pushed out through the nearest face (dist < 0 then).
inline WallPoint closest_point(const Box& b, const Vec3& x) {
  const Vec3 c = x.cwiseMax(b.lo).cwiseMin(b.hi);
  const Vec3 d = c - x;
  const double r2 = d.squaredNorm();
  if (r2 > 0.0) {
    const double r = std::sqrt(r2);
    return {d / r, r};
  }
  int axis = 0;
  double depth = INFINITY, sign = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double to_lo = x[a] - b.lo[a], to_hi = b.hi[a] - x[a];
    if (to_lo < depth) { depth = to_lo; axis = a; sign = -1.0; }
    if (to_hi < depth) { depth = to_hi; axis = a; sign = 1.0; }
  }
  Vec3 n = Vec3::Zero();
  n[axis] = -sign;  // outward normal of the nearest face is sign * e_axis
  return {n, -depth};
}

inline WallPoint closest_point(const std::variant<Plane, Box>& shape, const Vec3& x) {
  return std::visit([&](const auto& s) { return closest_point(s, x); }, shape);
}

inline void translate(std::variant<Plane, Box>& shape, const Vec3& dx) {
  if (auto* p = std::get_if<Plane>(&shape)) {
    p->point += dx;
  } else {
    auto& b = std::get<Box>(shape);
    b.lo += dx;
    b.hi += dx;
  }
}

}  // namespace recoat::detail
