// The stick-slip spring's rotation into a new tangent plane (engine/src/contact/coulomb_spring.hpp),
// held to its invariants: the spring keeps its length and ends in the new tangent plane, along
// the projection of the old spring, for rotations from round-off size to a right angle (small
// ones take a series, larger ones the roots: both must meet the same bounds).
#include <gtest/gtest.h>

#include <cmath>

#include "contact/coulomb_spring.hpp"

namespace recoat::detail {
namespace {

TEST(CoulombSpring, RotationKeepsLengthAndEndsInTheNewTangentPlane) {
  const double length = 3.7e-8;  // [m]
  const Vec3 n0 = Vec3(0.3, -0.5, 0.8).normalized();
  const Vec3 t0 = n0.cross(Vec3(1.0, 0.0, 0.0)).normalized();  // in n0's tangent plane
  const Vec3 axis = n0.cross(t0);                              // turn n towards t0
  int series = 0, roots = 0;
  for (double angle : {1e-12, 1e-9, 1e-6, 1e-4, 3e-3, 9.9e-3, 1.01e-2, 3e-2, 0.3, 1.0, 1.5}) {
    const Vec3 n = (std::cos(angle) * n0 + std::sin(angle) * t0).normalized();
    Vec3 xi = length * t0;
    std::uint8_t stick = 1;
    // No relative velocity and no cap: the step only rotates the spring (and sticks).
    const Vec3 f = coulomb_spring({&xi, &stick}, n, Vec3::Zero(), 10.0, 0.1, 0.0, 1e300, 1e-6, false);
    const Vec3 expected = length * (t0 - n.dot(t0) * n).normalized();
    EXPECT_NEAR(xi.norm(), length, 4e-16 * length) << "angle " << angle;
    EXPECT_LE(std::abs(xi.dot(n)), 4e-16 * length) << "angle " << angle;
    EXPECT_LE((xi - expected).norm(), 4e-16 * length) << "angle " << angle;
    EXPECT_LE((f + 10.0 * xi).norm(), 1e-15 * f.norm());  // the stuck spring's force
    EXPECT_EQ(stick, 1);
    EXPECT_NEAR(axis.dot(xi), 0.0, 4e-16 * length);  // stays in the plane of the rotation
    (std::sin(angle) * std::sin(angle) <= 1e-4 ? series : roots) += 1;
  }
  EXPECT_GE(series, 3);  // both branches were exercised
  EXPECT_GE(roots, 3);
}

}  // namespace
}  // namespace recoat::detail
