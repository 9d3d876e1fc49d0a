// A sphere on a frictional floor (no adhesion). Lever arm to the contact point a = R - delta
// with delta = m g / k_N; moment of inertia I = 0.4 m R^2.
//  * Launched sliding at v0 without spin: angular momentum about the contact point is conserved,
//    so it ends rolling at v = v0 m a^2 / (m a^2 + I), i.e. 5/7 v0 for a = R.
//  * Rolling with the viscous law M = -eta F_N R w_perp: (I + m a^2) dw/dt = -eta m g R w, so the
//    speed decays exponentially at the rate eta m g R / (I + m a^2).
//  * Rolling with the spring law in its plastic (capped) regime: |M| = mu_R F_N a, a constant
//    deceleration mu_R m g a^2 / (I + m a^2).
#include <gtest/gtest.h>

#include <cmath>

#include "scenes.hpp"

namespace recoat::test {
namespace {

constexpr double kR = 17e-6, kK = 0.05, kG = 9.81;

struct Roller {
  Simulation sim;
  double a;  // lever arm R - delta
};

Roller make_roller(const RollingModel& rolling, double v0, bool rolling_start,
                   SlipHistory slip = SlipHistory::skip_after_slip, double dt_fraction = 0.1) {
  const double m = mass_of(kR), delta = m * kG / kK, a = kR - delta;
  Scene s;
  s.domain.lo = Vec3(0, -2e-4, -1e-4);
  s.domain.hi = Vec3(4e-4, 2e-4, 3e-4);
  s.domain.periodic[0] = true;  // rolls on for ever through the periodic x direction
  s.domain.periodic[1] = false;
  s.domain.periodic[2] = false;
  ContactLaw law = normal_only(kK, 0.4, true);
  law.tangential.friction = 0.4;
  law.rolling = rolling;
  law.tangential.slip_history = slip;
  s.interactions = {law};
  s.walls.push_back(floor_plane(0.0));
  Particle p = sphere(0, Vec3(1e-4, 0, a), kR, Vec3(v0, 0, 0));
  if (rolling_start) p.angular_velocity = Vec3(0, v0 / a, 0);
  s.particles = {p};
  SimulationOptions o;
  o.time_step = 0.2 * std::sqrt(m / kK) * dt_fraction;
  return {Simulation(s, o), a};
}

double speed(const Simulation& sim) { return sim.snapshot().velocity[0].x(); }
// Mean of the speed over n steps, to average out the tangential spring's small oscillation.
double mean_speed(Simulation& sim, int n) {
  double sum = 0;
  for (int i = 0; i < n; ++i) {
    sim.step();
    sum += speed(sim);
  }
  return sum / n;
}

TEST(Rolling, SlidingSphereEndsRollingAtFiveSevenths) {
  const double v0 = 0.01;
  Roller r = make_roller({}, v0, false);
  const double m = mass_of(kR), inertia = 0.4 * m * kR * kR;
  r.sim.run(static_cast<std::uint64_t>(0.005 / r.sim.time_step()));  // sliding ends after ~0.7 ms
  const double expect = v0 * m * r.a * r.a / (m * r.a * r.a + inertia);
  EXPECT_NEAR(expect / v0, 5.0 / 7.0, 0.002);  // a is within 0.1 % of R
  EXPECT_NEAR(mean_speed(r.sim, 2000), expect, 1e-3 * expect);
  // Rolling without slip: v = w a.
  EXPECT_NEAR(r.sim.snapshot().angular_velocity[0].y() * r.a, expect, 2e-3 * expect);
}

// Friction force during the slip phase, as a fraction of mu m g, measured from the speed lost.
double sliding_friction_ratio(SlipHistory slip, double dt_fraction) {
  const double v0 = 0.01, mu_g = 0.4 * kG;
  Roller r = make_roller({}, v0, false, slip, dt_fraction);
  r.sim.run(static_cast<std::uint64_t>(3e-4 / r.sim.time_step()));  // sliding lasts ~0.7 ms
  return (v0 - speed(r.sim)) / (mu_g * r.sim.time());
}

TEST(Rolling, CoulombSlidingAlwaysIncrementGivesMuMG) {
  // While the contact point slips, the friction force is mu m g: v(t) = v0 - mu g t.
  EXPECT_NEAR(sliding_friction_ratio(SlipHistory::always_increment, 1.0), 1.0, 1e-3);
  EXPECT_NEAR(sliding_friction_ratio(SlipHistory::always_increment, 0.1), 1.0, 1e-3);
}

TEST(Rolling, CoulombSlidingWith4CRuleConvergesToMuMGAtFirstOrder) {
  // 4C's rule skips the spring increment after a slip step, so the next trial force falls short
  // of the cap by d_T * (change of v_t) and the contact alternates stick and slip: on a
  // decelerating contact the friction is low by an amount proportional to dt (measured: 19 % at
  // the default step, 2 % at a tenth of it).
  const double coarse = 1.0 - sliding_friction_ratio(SlipHistory::skip_after_slip, 0.1);
  const double fine = 1.0 - sliding_friction_ratio(SlipHistory::skip_after_slip, 0.025);
  EXPECT_GT(coarse, 0.0);
  EXPECT_LT(coarse, 0.03);
  EXPECT_NEAR(coarse / fine, 4.0, 0.8);  // a 4x smaller step, 4x smaller shortfall
}

TEST(Rolling, ViscousLawDecaysAtPredictedRate) {
  const double m = mass_of(kR), inertia = 0.4 * m * kR * kR;
  RollingModel rolling;
  rolling.law = RollingLaw::viscous;
  rolling.viscous_coefficient = 2.4e-4;  // [s]; of the order 4C's formula gives (docs/model.md 14.1)
  Roller r = make_roller(rolling, 0.01, true);
  const double rate = rolling.viscous_coefficient * m * kG * kR / (inertia + m * r.a * r.a);
  const auto n = static_cast<int>(2e-4 / r.sim.time_step());
  r.sim.run(static_cast<std::uint64_t>(1e-3 / r.sim.time_step()));
  const double v1 = mean_speed(r.sim, n), t1 = r.sim.time();
  r.sim.run(static_cast<std::uint64_t>(8e-3 / r.sim.time_step()));
  const double v2 = mean_speed(r.sim, n), t2 = r.sim.time();
  const double measured = std::log(v1 / v2) / (t2 - t1);
  EXPECT_NEAR(measured, rate, 0.01 * rate);
}

// eta_R = 1 s on a resting 17 um sphere: dt D / I = dt eta g / (0.4 R) = 12 at the default step,
// where an explicit kick would multiply the spin by 1 - 12 each step. The implicit treatment
// (forces.hpp) only takes energy out: the kinetic energy never rises and the sphere stops.
TEST(Rolling, UnderResolvedViscousLawOnlyDissipates) {
  RollingModel rolling;
  rolling.law = RollingLaw::viscous;
  rolling.viscous_coefficient = 1.0;
  Roller r = make_roller(rolling, 0.01, true, SlipHistory::skip_after_slip, 1.0);
  const double dt = r.sim.time_step(), g_over = kG / (0.4 * kR);
  EXPECT_GT(dt * rolling.viscous_coefficient * g_over, 10.0);
  auto kinetic = [&] { const Diagnostics d = r.sim.diagnostics(); return d.kinetic_translational + d.kinetic_rotational; };
  const double e0 = kinetic();
  double last = e0;
  for (int k = 0; k < 200; ++k) {
    r.sim.step();
    const double e = kinetic();
    ASSERT_LE(e, last * (1 + 1e-9) + 1e-30) << "step " << k;
    last = e;
  }
  r.sim.run(static_cast<std::uint64_t>(2e-3 / dt));
  EXPECT_LT(kinetic(), 1e-6 * e0);
}

// Three unequal spheres held in a chain by adhesion, no gravity, no friction, spinning at random:
// normal and adhesive forces are central, so the viscous rolling moments alone change the spins,
// and, equal and opposite in each contact, they keep the total spin sum I_i w_i, however strong
// (eta_R = 0.05 s: dt D / I far above 1, and unequal between the spheres). The relative spin
// perpendicular to each contact dies out; the part about the chain's axis is left alone.
TEST(Rolling, StrongViscousLawKeepsTheTotalSpin) {
  Scene s;
  s.domain = periodic_box(400e-6, true, true, true);
  s.gravity = Vec3::Zero();
  ContactLaw law = normal_only(0.2, 0.4, false);
  law.adhesion.surface_energy = 4e-4;
  law.rolling.law = RollingLaw::viscous;
  law.rolling.viscous_coefficient = 0.05;
  s.interactions = {law};
  const double r[3] = {10e-6, 17e-6, 24e-6};
  const double x1 = r[0] + r[1] - 0.05e-6, x2 = x1 + r[1] + r[2] - 0.05e-6;
  s.particles = {sphere(0, Vec3(100e-6, 200e-6, 200e-6), r[0]), sphere(1, Vec3(100e-6 + x1, 200e-6, 200e-6), r[1]),
                 sphere(2, Vec3(100e-6 + x2, 200e-6, 200e-6), r[2])};
  s.particles[0].angular_velocity = Vec3(300, -500, 800);
  s.particles[1].angular_velocity = Vec3(-200, 100, -400);
  s.particles[2].angular_velocity = Vec3(50, 700, 100);
  Simulation sim(s);
  auto spin = [&] {
    const auto p = sim.snapshot();
    Vec3 total = Vec3::Zero();
    for (std::size_t k = 0; k < p.size(); ++k) total += 0.4 * mass_of(p.radius[k]) * p.radius[k] * p.radius[k] * p.angular_velocity[k];
    return total;
  };
  const Vec3 l0 = spin();
  sim.run(3000);
  const auto p = sim.snapshot();
  ASSERT_EQ(p.size(), 3u);
  EXPECT_LT((spin() - l0).norm(), 1e-12 * l0.norm());
  for (std::size_t k = 0; k + 1 < p.size(); ++k) {
    const Vec3 dw = p.angular_velocity[p.index_of(k)] - p.angular_velocity[p.index_of(k + 1)];
    EXPECT_LT(std::hypot(dw.y(), dw.z()), 1e-6 * 800) << "contact " << k;  // the chain lies along x
  }
  EXPECT_GT(sim.diagnostics().contacts_particle, 1u);
}

// The viscous law on the floor only (the particles' own law has none): two spheres rolling side by
// side, 2 um apart (pair-list neighbours, never in contact), decay at the same predicted rate.
TEST(Rolling, ViscousLawOnAWallAloneDecaysAtPredictedRate) {
  RollingModel rolling;
  rolling.law = RollingLaw::viscous;
  rolling.viscous_coefficient = 2.4e-4;
  const double m = mass_of(kR), inertia = 0.4 * m * kR * kR, delta = m * kG / kK, a = kR - delta, v0 = 0.01;
  Scene s;
  s.domain.lo = Vec3(0, -2e-4, -1e-4);
  s.domain.hi = Vec3(4e-4, 2e-4, 3e-4);
  s.domain.periodic[0] = true;
  ContactLaw pair = normal_only(kK, 0.4, true), wall = pair;
  pair.tangential.friction = wall.tangential.friction = 0.4;
  wall.rolling = rolling;
  s.interactions = {pair, wall};
  s.walls.push_back(floor_plane(0.0, 1));
  for (int k = 0; k < 2; ++k) {
    Particle p = sphere(k, Vec3(1e-4, k * (2 * kR + 2e-6), a), kR, Vec3(v0, 0, 0));
    p.angular_velocity = Vec3(0, v0 / a, 0);
    s.particles.push_back(p);
  }
  SimulationOptions o;
  o.time_step = 0.02 * std::sqrt(m / kK);
  Simulation sim(s, o);
  const double rate = rolling.viscous_coefficient * m * kG * kR / (inertia + m * a * a);
  sim.run(static_cast<std::uint64_t>(1e-3 / sim.time_step()));
  const auto v1 = sim.snapshot().velocity;
  const double t1 = sim.time();
  sim.run(static_cast<std::uint64_t>(8e-3 / sim.time_step()));
  const auto v2 = sim.snapshot().velocity;
  for (int k = 0; k < 2; ++k)
    EXPECT_NEAR(std::log(v1[k].x() / v2[k].x()) / (sim.time() - t1), rate, 0.02 * rate) << "sphere " << k;
}

TEST(Rolling, SpringLawDeceleratesAtConstantPlasticRate) {
  const double m = mass_of(kR), inertia = 0.4 * m * kR * kR;
  RollingModel rolling;
  rolling.law = RollingLaw::spring;
  rolling.friction = 0.05;
  Roller r = make_roller(rolling, 0.004, true);
  const double decel = rolling.friction * m * kG * r.a * r.a / (inertia + m * r.a * r.a);
  const auto n = static_cast<int>(2e-4 / r.sim.time_step());
  r.sim.run(static_cast<std::uint64_t>(1e-3 / r.sim.time_step()));
  const double v1 = mean_speed(r.sim, n), t1 = r.sim.time();
  r.sim.run(static_cast<std::uint64_t>(4e-3 / r.sim.time_step()));
  const double v2 = mean_speed(r.sim, n), t2 = r.sim.time();
  EXPECT_GT(v2, 0.0);  // still rolling: the window is in the plastic regime
  EXPECT_NEAR((v1 - v2) / (t2 - t1), decel, 0.01 * decel);
}

TEST(Rolling, NoRollingResistanceKeepsRolling) {
  Roller r = make_roller({}, 0.01, true);
  r.sim.run(static_cast<std::uint64_t>(0.005 / r.sim.time_step()));
  EXPECT_NEAR(mean_speed(r.sim, 500), 0.01, 1e-4 * 0.01);
}

}  // namespace
}  // namespace recoat::test
