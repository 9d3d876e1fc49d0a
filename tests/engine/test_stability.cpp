// Guards: a time step past the bound is refused up front; with the opt-in, the blow-up it
// causes is caught by a guard with a diagnosis, not by a crash or NaN results.
#include <gtest/gtest.h>

#include <cmath>

#include "scenes.hpp"

namespace recoat::test {
namespace {

Scene dense_heap() {
  Scene s;
  s.domain = periodic_box(200e-6, true, true, false);
  s.domain.hi.z() = 600e-6;
  s.walls.push_back(floor_plane(0.0));
  s.particles = random_gas(s.domain, 200, 10e-6, 20e-6, 0.05, 0.0, 9);
  return s;
}

TEST(Stability, TimeStepAboveBoundIsRefusedWithTheBound) {
  const Scene s = dense_heap();
  const double bound = Simulation(s).critical_time_step();
  EXPECT_NEAR(bound, 0.2 * std::sqrt(mass_of(10e-6) / 0.05), 0.02 * bound);  // smallest ~10 um
  SimulationOptions o;
  o.time_step = 1.5 * bound;
  try {
    Simulation sim(s, o);
    FAIL() << "expected InvalidScene";
  } catch (const InvalidScene& e) {
    ASSERT_EQ(e.errors().size(), 1u);
    EXPECT_EQ(e.errors()[0].field, "numerics.time_step");
    EXPECT_NE(e.errors()[0].allowed.find("0.2*sqrt(m_min/k_N)"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("numerics.time_step"), std::string::npos);
  }
}

TEST(Stability, UnsafeStepBlowUpIsCaughtByAGuard) {
  SimulationOptions o;
  const Scene s = dense_heap();
  o.time_step = 8.0 * Simulation(s).critical_time_step();
  o.allow_unsafe_time_step = true;
  Simulation sim(s, o);
  try {
    sim.run(200000);
    FAIL() << "expected UnstableRun";
  } catch (const UnstableRun& e) {
    const Diagnosis& d = e.diagnosis();
    EXPECT_TRUE(d.check == "overlap" || d.check == "kinetic_energy" || d.check == "non_finite") << d.check;
    EXPECT_GT(d.step, 0u);
    EXPECT_GT(d.time, 0.0);
    EXPECT_FALSE(d.particle_ids.empty());
    EXPECT_NE(d.hint.find("bound"), std::string::npos);
  }
  EXPECT_THROW(sim.run(1), std::logic_error);  // a broken run cannot go on
}

TEST(Stability, RunawayOverlapNamesThePair) {
  Scene s = empty_scene();
  // 1 m/s head-on at k_N = 0.05 N/m: the overlap would reach ~1.4 R.
  s.particles = {sphere(4, Vec3(-11e-6, 0, 0), 10e-6, Vec3(0.5, 0, 0)), sphere(9, Vec3(11e-6, 0, 0), 10e-6, Vec3(-0.5, 0, 0))};
  SimulationOptions o;
  o.max_relative_overlap = 0.1;
  Simulation sim(s, o);
  try {
    sim.run(1000);
    FAIL() << "expected UnstableRun";
  } catch (const UnstableRun& e) {
    EXPECT_EQ(e.diagnosis().check, "overlap");
    EXPECT_EQ(e.diagnosis().particle_ids, (std::vector<std::uint64_t>{4, 9}));
  }
}

TEST(Stability, SqueezeUnderADrivenWallNamesTheParticleAndTheWall) {
  // A 10 um sphere on a floor, a block driven down on it at 10 mm/s: the gap closes below its
  // diameter, the block presses on whatever the force, and the overlap passes any limit.
  Scene s = empty_scene();
  s.walls.push_back(Wall{"floor", Box{Vec3(-1e-4, -1e-4, -1e-4), Vec3(1e-4, 1e-4, 0)}, Vec3::Zero(), 0});
  s.walls.push_back(Wall{"press", Box{Vec3(-1e-4, -1e-4, 21e-6), Vec3(1e-4, 1e-4, 1e-4)}, Vec3(0, 0, -0.01), 0});
  s.particles = {sphere(7, Vec3(0, 0, 10e-6), 10e-6)};
  SimulationOptions o;
  o.max_relative_overlap = 0.5;
  Simulation sim(s, o);
  try {
    sim.run(static_cast<std::uint64_t>(0.003 / sim.time_step()));  // the press travels 30 um
    FAIL() << "expected UnstableRun";
  } catch (const UnstableRun& e) {
    const Diagnosis& d = e.diagnosis();
    EXPECT_EQ(d.check, "overlap");
    EXPECT_EQ(d.particle_ids, (std::vector<std::uint64_t>{7}));
    EXPECT_NE(d.message.find("particle 7 (radius 1e-05 m)"), std::string::npos) << d.message;
    // The deepest contact may be either side of the squeeze; the driven one is named either way.
    EXPECT_NE(d.message.find("'press'"), std::string::npos) << d.message;
    EXPECT_NE(d.hint.find("driven"), std::string::npos) << d.hint;
    EXPECT_NE(d.hint.find("numerics.max_relative_overlap"), std::string::npos) << d.hint;
    // Quasi-static (the press moves 0.2 um per contact response time): floor and press share the
    // squeeze, so 0.5 R = 5 um each is reached when the gap is 10 um, after 11 um of travel.
    EXPECT_NEAR(d.time, 11e-6 / 0.01, 0.05 * 1.1e-3);
  }
}

// A heap settling with eta_R = 0.05 s (dt D / I far above 1 in every loaded contact) runs
// cleanly: the implicit rolling damping (forces.hpp) is stable where the explicit moment spun
// particles up. From the settled heap the fast path on two threads is held to the reference
// for 100 steps (longer runs part by round-off amplified through the heap's contacts).
TEST(Stability, StronglyDampedViscousRollingSettlesCleanly) {
  Scene s = dense_heap();
  s.interactions[0].rolling.law = RollingLaw::viscous;
  s.interactions[0].rolling.viscous_coefficient = 0.05;
  SimulationOptions two;
  two.threads = 2;
  Simulation settle(s, two);
  EXPECT_NO_THROW(settle.run(6000));
  const Diagnostics d = settle.diagnostics();
  EXPECT_GT(d.dissipated_work, 0.0);
  EXPECT_GT(d.contacts_particle, 100u);  // a heap, not a gas
  const ParticleSnapshot heap = settle.snapshot();
  s.particles.clear();
  double w_max = 0.0;
  for (std::size_t k = 0; k < heap.size(); ++k) {
    Particle q = sphere(heap.id[k], heap.position[k], heap.radius[k], heap.velocity[k]);
    q.angular_velocity = heap.angular_velocity[k];
    w_max = std::max(w_max, q.angular_velocity.norm());
    s.particles.push_back(q);
  }
  SimulationOptions ref;
  ref.threads = 1;
  ref.force_path = ForcePath::reference;
  Simulation fast(s, two), slow(s, ref);
  fast.run(100);
  slow.run(100);
  const auto a = fast.snapshot(), b = slow.snapshot();
  double dx = 0.0, dw = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const std::size_t m = b.index_of(a.id[k]);
    dx = std::max(dx, (a.position[k] - b.position[m]).norm());
    dw = std::max(dw, (a.angular_velocity[k] - b.angular_velocity[m]).norm());
  }
  EXPECT_LT(dx, 1e-14);
  EXPECT_LT(dw, 1e-9 * std::max(w_max, 1.0));
}

TEST(Stability, EnergyCreationTripsKineticEnergyGuard) {
  // Overlap guard off: only the kinetic-energy check can stop this unsafe run.
  SimulationOptions o;
  const Scene s = dense_heap();
  o.time_step = 8.0 * Simulation(s).critical_time_step();
  o.allow_unsafe_time_step = true;
  o.max_relative_overlap = 1e9;
  o.energy_check_interval = 1;
  Simulation sim(s, o);
  try {
    sim.run(200000);
    FAIL() << "expected UnstableRun";
  } catch (const UnstableRun& e) {
    EXPECT_TRUE(e.diagnosis().check == "kinetic_energy" || e.diagnosis().check == "non_finite") << e.what();
  }
}

TEST(Stability, DefaultStepRunsTheSameHeapCleanly) {
  Simulation sim(dense_heap());
  sim.run(5000);
  const Diagnostics d = sim.diagnostics();
  EXPECT_TRUE(std::isfinite(d.total_energy));
  EXPECT_GT(d.dissipated_work, 0.0);
  EXPECT_LT(d.peak_relative_overlap, 0.25);
}

// A strongly damped law (e = 0.01, damping ratio 0.83) shortens the default step by
// zeta(0.4)/zeta(0.01) = 0.339, and a heap settles under it without tripping a guard; at the
// undamped bound 0.2 sqrt(m/k) the same heap is caught by the energy guard.
TEST(Stability, StrongDampingShortensTheDefaultStepAndRunsCleanly) {
  Scene s = dense_heap();
  const double bound_04 = Simulation(s).critical_time_step();
  s.interactions[0].normal.restitution = 0.01;
  s.interactions[0].adhesion.surface_energy = 1e-4;
  const double bound_001 = Simulation(s).critical_time_step();
  const double zeta = [](double e) { return -std::log(e) / std::sqrt(M_PI * M_PI + std::log(e) * std::log(e)); }(0.4) /
                      [](double e) { return -std::log(e) / std::sqrt(M_PI * M_PI + std::log(e) * std::log(e)); }(0.01);
  EXPECT_NEAR(bound_001 / bound_04, zeta, 1e-12);
  Simulation sim(s);
  EXPECT_NO_THROW(sim.run(20000));
  EXPECT_TRUE(std::isfinite(sim.diagnostics().total_energy));
  SimulationOptions o;
  o.time_step = bound_04;
  o.allow_unsafe_time_step = true;
  Simulation fast(s, o);
  EXPECT_THROW(fast.run(20000), UnstableRun);
}

}  // namespace
}  // namespace recoat::test
