// The fast force path (neighbour lists, cell-sorted storage and its history transfer, the thread
// split and its spill bands, one kernel per law combination) held to the reference path (every
// pair and wall in id order on one thread, history by id): on small random scenes with walls,
// periodic images and a moving box, for every combination of the contact sub-models, on 1 and 2
// threads. The two sum forces in different orders, so they agree to rounding, grown by the
// dynamics over the steps compared; a wrong force, torque or history would differ at once.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "recoat/recoating.hpp"
#include "recoat/simulation.hpp"

namespace recoat {
namespace {

Scene random_scene(const ContactLaw& law, unsigned seed) {
  Scene s;
  s.domain.lo = Vec3(0, 0, 0);
  s.domain.hi = Vec3(0.3e-3, 0.25e-3, 0.4e-3);
  s.domain.periodic[0] = s.domain.periodic[1] = true;
  s.domain.periodic[2] = false;
  s.materials = {Material{}};
  s.interactions = {law, law};
  s.walls = {{"floor", Plane{Vec3::Zero(), Vec3::UnitZ()}, Vec3::Zero(), 1},
             {"box", Box{Vec3(0.12e-3, -1, 0), Vec3(0.16e-3, 1, 60e-6)}, Vec3(0.02, 0, 0), 1}};
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double pitch = 38e-6;  // diameters up to 40 um: some start in contact
  std::uint64_t id = 0;
  for (int iz = 0; iz < 4; ++iz)
    for (int iy = 0; iy < 6; ++iy)
      for (int ix = 0; ix < 7; ++ix) {
        Particle p;
        p.radius = 14e-6 + 6e-6 * u(rng);
        p.position = Vec3((ix + 0.5) * pitch + 3e-6 * u(rng), (iy + 0.5) * pitch + 3e-6 * u(rng),
                          p.radius + 2e-6 + iz * pitch + 3e-6 * u(rng));
        if (p.position.x() > 0.11e-3 && p.position.x() < 0.17e-3 && p.position.z() < 90e-6) continue;  // the box
        p.velocity = 0.02 * Vec3(u(rng), u(rng), u(rng));
        p.angular_velocity = 300.0 * Vec3(u(rng), u(rng), u(rng));
        p.id = 1000 - id++;  // ids against the storage order
        s.particles.push_back(p);
      }
  return s;
}

struct Deviation {
  double position = 0, velocity = 0, spin = 0;  // largest, relative to r_min, |v|_max, |w|_max
};

// Runs both paths for `chunks` x 50 steps; counts the contacts seen at the chunk ends.
Deviation run_both(const Scene& scene, int threads, int chunks, std::uint64_t& pair_contacts, std::uint64_t& wall_contacts) {
  SimulationOptions fast, ref;
  fast.threads = threads;
  ref.threads = 1;
  ref.force_path = ForcePath::reference;
  Simulation a(scene, fast), b(scene, ref);
  EXPECT_EQ(a.threads(), threads);
  pair_contacts = wall_contacts = 0;
  for (int c = 0; c < chunks; ++c) {
    a.run(50);
    b.run(50);
    const Diagnostics d = b.diagnostics();
    pair_contacts += d.contacts_particle;
    wall_contacts += d.contacts_wall;
  }
  const ParticleSnapshot sa = a.snapshot(), sb = b.snapshot();
  EXPECT_EQ(sa.size(), sb.size());
  std::map<std::uint64_t, std::size_t> at;
  for (std::size_t k = 0; k < sb.size(); ++k) at[sb.id[k]] = k;
  double v_max = 0, w_max = 0;
  for (std::size_t k = 0; k < sb.size(); ++k) {
    v_max = std::max(v_max, sb.velocity[k].norm());
    w_max = std::max(w_max, sb.angular_velocity[k].norm());
  }
  Deviation d;
  for (std::size_t k = 0; k < sa.size(); ++k) {
    const std::size_t m = at.at(sa.id[k]);
    Vec3 dx = sa.position[k] - sb.position[m];
    for (int ax = 0; ax < 2; ++ax) {  // periodic x, y: the nearest image
      const double len = scene.domain.hi[ax] - scene.domain.lo[ax];
      dx[ax] -= len * std::round(dx[ax] / len);
    }
    d.position = std::max(d.position, dx.norm() / 8e-6);
    d.velocity = std::max(d.velocity, (sa.velocity[k] - sb.velocity[m]).norm() / v_max);
    d.spin = std::max(d.spin, (sa.angular_velocity[k] - sb.angular_velocity[m]).norm() / w_max);
  }
  return d;
}

ContactLaw law_of(bool tangential, RollingLaw rolling, bool adhesion) {
  ContactLaw c;
  c.normal.stiffness = adhesion ? paper_stiffness(4e-4) : 0.05;
  c.normal.restitution = 0.4;
  c.tangential.friction = tangential ? 0.4 : 0.0;
  c.rolling.law = rolling;
  c.rolling.viscous_coefficient = rolling == RollingLaw::viscous ? 1e-4 : 0.0;
  c.rolling.friction = rolling == RollingLaw::spring ? 0.1 : 0.0;
  c.adhesion.surface_energy = adhesion ? 4e-4 : 0.0;
  return c;
}

TEST(ReferenceForces, FastKernelsMatchTheReferenceForEveryLawCombination) {
  unsigned seed = 1;
  for (bool tangential : {false, true})
    for (RollingLaw rolling : {RollingLaw::none, RollingLaw::viscous, RollingLaw::spring})
      for (bool adhesion : {false, true}) {
        const Scene scene = random_scene(law_of(tangential, rolling, adhesion), seed++);
        for (int threads : {1, 2}) {
          std::uint64_t pair_contacts = 0, wall_contacts = 0;
          const Deviation d = run_both(scene, threads, 4, pair_contacts, wall_contacts);
          const std::string what = std::string("friction ") + (tangential ? "on" : "off") + ", rolling " +
                                   std::to_string(static_cast<int>(rolling)) + ", adhesion " +
                                   (adhesion ? "on" : "off") + ", " + std::to_string(threads) + " threads";
          EXPECT_GT(pair_contacts, 20u) << what;
          EXPECT_GE(wall_contacts, 8u) << what;  // the floor and the box (10 to 40 here)
          // Measured: at most 2.3e-13 (position) and 2.3e-14 (velocities) over the 24 cases.
          EXPECT_LT(d.position, 1e-11) << what;
          EXPECT_LT(d.velocity, 1e-11) << what;
          EXPECT_LT(d.spin, 1e-11) << what;
        }
      }
}

// A wrong piece is seen: the same scene with another friction coefficient is far off.
TEST(ReferenceForces, TheComparisonSeesADifferentLaw) {
  const Scene scene = random_scene(law_of(true, RollingLaw::spring, true), 5);
  Scene other = scene;
  other.interactions[0].tangential.friction = 0.41;
  SimulationOptions ref;
  ref.threads = 1;
  ref.force_path = ForcePath::reference;
  Simulation a(scene, SimulationOptions{}), b(other, ref);
  a.run(200);
  b.run(200);
  double w_diff = 0;
  const auto sa = a.snapshot(), sb = b.snapshot();
  std::map<std::uint64_t, std::size_t> at;
  for (std::size_t k = 0; k < sb.size(); ++k) at[sb.id[k]] = k;
  for (std::size_t k = 0; k < sa.size(); ++k)
    w_diff = std::max(w_diff, (sa.angular_velocity[k] - sb.angular_velocity[at.at(sa.id[k])]).norm());
  EXPECT_GT(w_diff, 1.0);  // rad/s, against spins of ~300
}

}  // namespace
}  // namespace recoat
