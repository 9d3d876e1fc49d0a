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

#include <random>

namespace recoat::test {

// n non-overlapping spheres with radii in [r_lo, r_hi] at random positions in the domain
// (rejection sampling), random velocities of scale v and angular velocities of scale w.
inline std::vector<Particle> random_gas(const Domain& d, std::size_t n, double r_lo, double r_hi, double v,
                                        double w, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Particle> out;
  const Vec3 ext = d.hi - d.lo;
  for (std::size_t tries = 0; out.size() < n && tries < 100000 * n; ++tries) {
    const double r = r_lo + (r_hi - r_lo) * u(rng);
    Vec3 x;
    for (int a = 0; a < 3; ++a) {
      const double margin = d.periodic[a] ? 0.0 : r;
      x[a] = d.lo[a] + margin + (ext[a] - 2 * margin) * u(rng);
    }
    bool free = true;
    for (const auto& q : out) {
      Vec3 dx = q.position - x;
      for (int a = 0; a < 3; ++a)
        if (d.periodic[a]) dx[a] -= ext[a] * std::round(dx[a] / ext[a]);
      if (dx.norm() < r + q.radius + 1e-7) { free = false; break; }
    }
    if (!free) continue;
    Particle p = sphere(out.size(), x, r, v * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5));
    p.angular_velocity = w * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
    out.push_back(p);
  }
  return out;
}

inline Domain periodic_box(double side, bool px, bool py, bool pz) {
  Domain d;
  d.lo = Vec3::Zero();
  d.hi = Vec3::Constant(side);
  d.periodic[0] = px;
  d.periodic[1] = py;
  d.periodic[2] = pz;
  return d;
}

}  // namespace recoat::test
