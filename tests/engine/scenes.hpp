#pragma once
// Small scenes shared by the engine tests. All SI units; Ti-6Al-4V density.
#include <cmath>
#include <numbers>

#include "recoat/simulation.hpp"

namespace recoat::test {

constexpr double kDensity = 4430.0;
inline double mass_of(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r * kDensity; }

// A bare law: linear spring-dashpot only (no friction, rolling or adhesion).
inline ContactLaw normal_only(double k = 0.05, double e = 0.4, bool cutoff = true) {
  ContactLaw law;
  law.normal = {k, e, cutoff};
  law.tangential.friction = 0.0;
  return law;
}

// A closed, non-periodic box of side `side` around the origin, no gravity, no walls.
inline Scene empty_scene(double side = 1e-3) {
  Scene s;
  s.domain.lo = Vec3::Constant(-side / 2);
  s.domain.hi = Vec3::Constant(side / 2);
  for (bool& p : s.domain.periodic) p = false;
  s.gravity = Vec3::Zero();
  s.interactions = {normal_only()};
  return s;
}

inline Particle sphere(std::uint64_t id, const Vec3& x, double r, const Vec3& v = Vec3::Zero()) {
  Particle p;
  p.id = id;
  p.position = x;
  p.radius = r;
  p.velocity = v;
  return p;
}

inline Wall floor_plane(double z = 0.0, int interaction = 0) {
  return Wall{"substrate", Plane{Vec3(0, 0, z), Vec3::UnitZ()}, Vec3::Zero(), interaction};
}

}  // namespace recoat::test
