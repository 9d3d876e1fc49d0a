// Walls [8]: closest-point contact on box faces, edges and corners; moving walls; particles
// leaving the domain; periodic wrapping; progress and cancellation.
#include <gtest/gtest.h>

#include <cmath>

#include "scenes.hpp"

namespace recoat::test {
namespace {

// Static force on a sphere of radius r overlapping a unit box [0,1e-4]^3 by delta along dir.
Vec3 box_force(const Vec3& dir, double r, double delta) {
  Scene s = empty_scene();
  const Vec3 corner_hi = Vec3::Constant(1e-4);
  s.walls.push_back(Wall{"block", Box{Vec3::Zero(), corner_hi}, Vec3::Zero(), 0});
  // Closest point on the box: the middle of the top face, of the top-right edge, or the corner.
  Vec3 closest = Vec3(5e-5, 5e-5, 1e-4);
  if (dir.x() > 0) closest.x() = 1e-4;
  if (dir.y() > 0) closest.y() = 1e-4;
  s.particles = {sphere(0, closest + (r - delta) * dir.normalized(), r)};
  Simulation sim(s);
  return sim.snapshot().force[0];
}

TEST(Walls, BoxFaceEdgeAndCornerPushAlongTheClosestPointNormal) {
  const double r = 10e-6, delta = 0.2e-6, k = 0.05;
  for (const Vec3& dir : {Vec3(0, 0, 1), Vec3(1, 0, 1), Vec3(1, 1, 1)}) {
    const Vec3 f = box_force(dir, r, delta);
    const Vec3 expect = k * delta * dir.normalized();
    EXPECT_LT((f - expect).norm(), 1e-9 * expect.norm()) << dir.transpose() << " got " << f.transpose();
  }
}

TEST(Walls, CentreInsideBoxIsPushedOutThroughNearestFace) {
  Scene s = empty_scene();
  s.walls.push_back(Wall{"block", Box{Vec3::Zero(), Vec3::Constant(1e-4)}, Vec3::Zero(), 0});
  s.particles = {sphere(0, Vec3(5e-5, 5e-5, 0.98e-4), 10e-6)};  // 2 um below the top face
  SimulationOptions o;
  o.max_relative_overlap = 10.0;
  Simulation sim(s, o);
  const Vec3 f = sim.snapshot().force[0];
  EXPECT_NEAR(f.z(), 0.05 * (10e-6 + 2e-6), 1e-12);
  EXPECT_NEAR(f.head<2>().norm(), 0.0, 1e-15);
}

TEST(Walls, ElasticMovingWallReflectsParticleAtTwiceItsSpeed) {
  // In the wall's frame the particle bounces back elastically: v_after = 2 v_wall.
  Scene s = empty_scene(2e-3);
  s.interactions = {normal_only(0.05, 1.0, true)};
  const double v = 0.01, r = 15e-6;
  s.walls.push_back(Wall{"blade", Box{Vec3(-2e-4, -1e-4, -1e-4), Vec3(-1e-4, 1e-4, 1e-4)}, Vec3(v, 0, 0), 0});
  s.particles = {sphere(0, Vec3(-1e-4 + r + 1e-6, 0, 0), r)};
  Simulation sim(s);
  sim.run(static_cast<std::uint64_t>(0.002 / sim.time_step()));
  const double m = mass_of(r);
  EXPECT_NEAR(sim.snapshot().velocity[0].x(), 2 * v, 1e-3 * v);
  const Diagnostics d = sim.diagnostics();
  EXPECT_NEAR(d.wall_work, 0.5 * m * 4 * v * v, 1e-3 * 2 * m * v * v);
  EXPECT_NEAR(d.dissipated_work, 0.0, 1e-3 * 2 * m * v * v);
  EXPECT_GT(sim.wall(0).shape.index(), 0u);  // still a Box
  EXPECT_NEAR(std::get<Box>(sim.wall(0).shape).lo.x(), -2e-4 + v * sim.time(), 1e-12);
}

TEST(Walls, ParticleLeavingTheDomainIsRemovedAndRecorded) {
  Scene s = empty_scene(1e-3);
  s.particles = {sphere(7, Vec3(0.45e-3, 0, 0), 10e-6, Vec3(1.0, 0, 0)), sphere(8, Vec3(0, 0, 0), 10e-6)};
  Simulation sim(s);
  sim.run(100);
  ASSERT_EQ(sim.removed().size(), 1u);
  EXPECT_EQ(sim.removed()[0].id, 7u);
  EXPECT_GT(sim.removed()[0].position.x(), 0.5e-3);
  EXPECT_NEAR(sim.removed()[0].time, (0.05e-3 / 1.0), 2 * sim.time_step());
  EXPECT_EQ(sim.particle_count(), 1u);
  EXPECT_EQ(sim.diagnostics().removed, 1u);
  EXPECT_EQ(sim.snapshot().id, (std::vector<std::uint64_t>{8}));
}

// A sink removes a particle the step its centre enters, recorded where and when it entered,
// and the energy it carries out keeps the balance closed; a particle beside the sink stays.
TEST(Walls, ParticleFallingIntoASinkIsRemovedWhereItEntered) {
  Scene s = empty_scene(1e-3);
  s.gravity = Vec3(0, 0, -9.81);
  const double top = -0.1e-3;  // the sink's top, 0.1 mm below the falling particle's start
  s.domain.sinks.push_back(Box{Vec3(0.0, -1.0, -1.0), Vec3(1.0, 1.0, top)});
  s.particles = {sphere(3, Vec3(0.2e-3, 0, 0), 10e-6), sphere(4, Vec3(-0.2e-3, 0, 0), 10e-6)};
  Simulation sim(s);
  const double t_fall = std::sqrt(2 * 0.1e-3 / 9.81);  // 4.5 ms
  sim.run(static_cast<std::uint64_t>(1.5 * t_fall / sim.time_step()));
  ASSERT_EQ(sim.removed().size(), 1u);
  const RemovedParticle& r = sim.removed()[0];
  EXPECT_EQ(r.id, 3u);
  EXPECT_NEAR(r.time, t_fall, 2 * sim.time_step());
  EXPECT_LT(r.position.z(), top);
  EXPECT_GT(r.position.z(), top - 2 * 9.81 * t_fall * sim.time_step());  // within a step's fall of its top
  EXPECT_NEAR(r.velocity.z(), -9.81 * t_fall, 9.81 * 2 * sim.time_step());
  EXPECT_EQ(sim.snapshot().id, (std::vector<std::uint64_t>{4}));  // beside the sink, falling on
  // The energy it carried out is its energy at the rebuild that removed it, whose velocity is
  // half a step behind its position (the closing kick of a step comes after the rebuild): the
  // balance closes to that half kick, m |v| g dt / 2, about 4e-4 of its fall's m g h here.
  const Diagnostics d = sim.diagnostics();
  const double m = mass_of(10e-6), dt = sim.time_step();
  const double v_removed = 9.81 * (t_fall + 17 * dt);  // removed within 16 steps of entering
  const double half_kick = m * v_removed * 9.81 * dt / 2;
  EXPECT_LT(std::abs(d.dissipated_work), 1.01 * half_kick);
  EXPECT_LT(half_kick, 1e-3 * m * 9.81 * 0.1e-3);
}

TEST(Walls, PeriodicCrossingKeepsTheParticleAndWrapsIt) {
  Scene s;
  s.domain = periodic_box(200e-6, false, true, false);
  s.gravity = Vec3::Zero();
  s.particles = {sphere(0, Vec3(1e-4, 195e-6, 1e-4), 10e-6, Vec3(0, 0.1, 0))};
  Simulation sim(s);
  sim.run(100);  // 100 * 3.9 us * 0.1 m/s = 39 um: across y = 200 um
  EXPECT_EQ(sim.particle_count(), 1u);
  const double y = sim.snapshot().position[0].y();
  EXPECT_GE(y, 0.0);
  EXPECT_LT(y, 200e-6);
  EXPECT_NEAR(y, 195e-6 + 0.1 * sim.time() - 200e-6, 1e-12);
}

TEST(Walls, ProgressIsReportedAndCancelStopsAtAWholeStep) {
  Scene s = empty_scene();
  s.particles = {sphere(0, Vec3::Zero(), 10e-6)};
  Simulation sim(s);
  std::vector<double> seen;
  sim.run(1000, [&](const Progress& p) { seen.push_back(p.fraction()); return true; }, 250);
  EXPECT_EQ(seen, (std::vector<double>{0.25, 0.5, 0.75, 1.0}));
  EXPECT_THROW(sim.run(1000, [](const Progress& p) { return p.step < 300; }, 100), Cancelled);
  EXPECT_EQ(sim.steps_done(), 1000u + 300u);
}

}  // namespace
}  // namespace recoat::test
