// Adhesion [6.1]: F_po = 4 pi gamma R_eff, plateau to g0 = sqrt(A/(24 pi gamma)), tail
// A R_eff/(6 g^2) to g* = g0/sqrt(c_FPO), zero beyond; acting at a distance. The expected
// values are computed here from those formulas, independently of the engine's adhesion code.
#include <gtest/gtest.h>

#include <cmath>

#include "scenes.hpp"

namespace recoat::test {
namespace {

constexpr double kGamma = 1e-4, kHamaker = 40e-20, kCfpo = 0.01;

ContactLaw adhesive_law(double k = 0.05) {
  ContactLaw law = normal_only(k, 0.4, true);
  law.adhesion = {kGamma, kHamaker, kCfpo};
  return law;
}

double g0() { return std::sqrt(kHamaker / (24 * M_PI * kGamma)); }
double gstar() { return g0() / std::sqrt(kCfpo); }

// Expected force on particle i along +n (towards j / the wall) at gap g, at rest.
double expected_force(double g, double r_eff, double k) {
  double f = 0.0;
  if (g <= g0()) f = 4 * M_PI * kGamma * r_eff;
  else if (g < gstar()) f = kHamaker * r_eff / (6 * g * g);
  if (g < 0) f -= k * (-g);  // spring pushes apart; no dashpot at rest
  return f;
}

TEST(Adhesion, ConstantsMatchModelTable) {
  EXPECT_NEAR(g0(), 7.28e-9, 0.01e-9);      // docs/model.md table, gamma_0
  EXPECT_NEAR(gstar(), 72.8e-9, 0.1e-9);
  EXPECT_NEAR(4 * M_PI * kGamma * 8.5e-6, 1.068e-8, 0.001e-8);  // two 34 um particles
}

TEST(Adhesion, PairForceGapCurvePointByPoint) {
  const double ri = 17e-6, rj = 10e-6, r_eff = ri * rj / (ri + rj), k = 0.05;
  const double gaps[] = {-0.5e-6, -1e-9, 0.0, 0.5 * g0(), g0(), 1.5 * g0(), 5 * g0(),
                         0.999 * gstar(), 1.001 * gstar(), 2 * gstar(), 5e-6};
  for (double g : gaps) {
    Scene s = empty_scene();
    s.interactions = {adhesive_law(k)};
    s.particles = {sphere(0, Vec3(0, 0, 0), ri), sphere(1, Vec3(ri + rj + g, 0, 0), rj)};
    Simulation sim(s);
    const auto p = sim.snapshot();
    const double f = expected_force(g, r_eff, k);
    EXPECT_NEAR(p.force[0].x(), f, 1e-9 * std::abs(f) + 1e-22) << "gap " << g;
    EXPECT_NEAR(p.force[1].x(), -f, 1e-9 * std::abs(f) + 1e-22) << "gap " << g;
  }
}

TEST(Adhesion, WallForceGapCurveUsesParticleRadius) {
  const double r = 12e-6, k = 0.05;
  for (double g : {-0.2e-6, 0.0, 0.7 * g0(), 3 * g0(), 0.99 * gstar(), 1.01 * gstar()}) {
    Scene s = empty_scene();
    s.interactions = {adhesive_law(k)};
    s.walls.push_back(floor_plane(0.0));
    s.particles = {sphere(0, Vec3(0, 0, r + g), r)};
    Simulation sim(s);
    const double f = expected_force(g, r, k);  // towards the wall, i.e. along -z
    EXPECT_NEAR(-sim.snapshot().force[0].z(), f, 1e-9 * std::abs(f) + 1e-22) << "gap " << g;
    EXPECT_NEAR(sim.wall_force(0).z(), f, 1e-9 * std::abs(f) + 1e-22);
  }
}

TEST(Adhesion, PotentialIsMinusIntegralOfForce) {
  // Central difference of the reported adhesive energy against the force (docs/model.md Q17).
  const double ri = 15e-6, rj = 15e-6, r_eff = 7.5e-6;
  auto energy_at = [&](double g) {
    Scene s = empty_scene();
    s.interactions = {adhesive_law()};
    s.particles = {sphere(0, Vec3(0, 0, 0), ri), sphere(1, Vec3(ri + rj + g, 0, 0), rj)};
    return Simulation(s).diagnostics().potential_adhesive;
  };
  for (double g : {-0.1e-6, 0.5 * g0(), 2 * g0(), 6 * g0()}) {
    const double h = 1e-3 * g0();
    const double dudg = (energy_at(g + h) - energy_at(g - h)) / (2 * h);
    const double f = g < 0 ? 4 * M_PI * kGamma * r_eff : expected_force(g, r_eff, 0.05);
    EXPECT_NEAR(dudg, f, 1e-4 * f) << "gap " << g;
  }
}

TEST(Adhesion, ParticleRestsOnSubstrateAtPullOffPlusWeightOverStiffness) {
  const double r = 10e-6, k = 0.05, m = mass_of(r);
  Scene s = empty_scene();
  s.gravity = Vec3(0, 0, -9.81);
  s.interactions = {adhesive_law(k)};
  s.walls.push_back(floor_plane(0.0));
  s.particles = {sphere(0, Vec3(0, 0, r + 0.5 * g0()), r)};  // within reach: snaps on
  Simulation sim(s);
  sim.run(static_cast<std::uint64_t>(0.01 / sim.time_step()));  // ~60 damping times
  const double delta = r - sim.snapshot().position[0].z();
  const double expect = (4 * M_PI * kGamma * r + m * 9.81) / k;
  EXPECT_NEAR(delta, expect, 1e-6 * expect);
  EXPECT_GT(expect, 0.025 * r);  // c_g = 4 pi gamma / k_N = 2.5 % (docs/model.md section 3), plus weight
}

// A sphere hanging under a fixed one separates exactly when its weight exceeds F_po.
double hanging_gap_after(double weight_over_pulloff) {
  const double rf = 20e-6, r = 15e-6, r_eff = rf * r / (rf + r), k = 0.05, m = mass_of(r);
  const double f_po = 4 * M_PI * kGamma * r_eff;
  const double g_acc = weight_over_pulloff * f_po / m;
  Scene s = empty_scene();
  s.gravity = Vec3(0, 0, -g_acc);
  s.interactions = {adhesive_law(k)};
  Particle top = sphere(0, Vec3(0, 0, 0), rf);
  top.fixed = true;
  // Start at the static overlap (F_po - m g)/k if it holds, else just touching.
  const double delta0 = std::max(0.0, (f_po - m * g_acc) / k);
  s.particles = {top, sphere(1, Vec3(0, 0, -(rf + r - delta0)), r)};
  SimulationOptions o;
  o.allow_unsafe_time_step = false;
  Simulation sim(s, o);
  sim.run(static_cast<std::uint64_t>(0.001 / sim.time_step()));  // ~7 damping times
  const auto p = sim.snapshot();
  EXPECT_EQ(p.size(), 2u);  // a fall of 1 ms stays inside the domain
  return (p.position[0] - p.position[1]).norm() - rf - r;
}

TEST(Adhesion, PairSeparatesAtPullOffForce) {
  EXPECT_LT(hanging_gap_after(0.995), 0.0);        // held: still in contact
  EXPECT_GT(hanging_gap_after(1.005), 10 * gstar());  // torn off and falling away
}

TEST(Adhesion, ZeroSurfaceEnergyExertsNoForceAtADistance) {
  Scene s = empty_scene();
  s.particles = {sphere(0, Vec3(0, 0, 0), 10e-6), sphere(1, Vec3(20e-6 + 0.5 * g0(), 0, 0), 10e-6)};
  Simulation sim(s);
  EXPECT_EQ(sim.snapshot().force[0].norm(), 0.0);
}

}  // namespace
}  // namespace recoat::test
