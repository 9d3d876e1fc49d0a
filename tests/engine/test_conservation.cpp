// Invariants: with e = 1, mu = 0 and no adhesion the dynamics is Hamiltonian and velocity
// Verlet keeps the energy within a bound of order dt^2; pair forces are equal and opposite,
// so in a periodic box without gravity or walls the linear momentum is conserved to round-off.
#include <gtest/gtest.h>

#include <cmath>

#include "scenes.hpp"

namespace recoat::test {
namespace {

Scene elastic_gas() {
  Scene s;
  s.domain = periodic_box(110e-6, true, true, true);
  s.gravity = Vec3::Zero();
  s.interactions = {normal_only(0.05, 1.0, true)};
  s.particles = random_gas(s.domain, 27, 10e-6, 18e-6, 0.02, 0.0, 7);
  return s;
}

// Largest |E(t) - E(0)| / E(0) over `steps`, sampled every 10 steps.
double max_energy_error(const Scene& scene, double dt, std::uint64_t steps) {
  SimulationOptions o;
  o.time_step = dt;
  Simulation sim(scene, o);
  const double e0 = sim.diagnostics().total_energy;
  double worst = 0.0;
  for (std::uint64_t s = 0; s < steps; s += 10) {
    sim.run(10);
    worst = std::max(worst, std::abs(sim.diagnostics().total_energy - e0) / e0);
  }
  return worst;
}

// Largest energy error during one elastic head-on collision of unequal spheres, enveloped over
// several phases of the contact relative to the step grid (a single phase can be lucky).
double collision_error_envelope(double dt_fraction) {
  double worst = 0.0;
  for (double offset : {0.0, 0.13e-6, 0.29e-6, 0.41e-6, 0.57e-6, 0.77e-6}) {
    Scene s = empty_scene();
    s.interactions = {normal_only(0.05, 1.0, true)};
    s.particles = {sphere(0, Vec3(-40e-6 + offset, 0, 0), 12e-6, Vec3(0.02, 0, 0)),
                   sphere(1, Vec3(40e-6, 0, 0), 18e-6, Vec3(-0.01, 0, 0))};
    const double dt = dt_fraction * Simulation(s).critical_time_step();
    worst = std::max(worst, max_energy_error(s, dt, static_cast<std::uint64_t>(0.006 / dt)));
  }
  return worst;
}

TEST(Conservation, ElasticEnergyErrorBoundShrinksLikeDtSquared) {
  const double coarse = collision_error_envelope(0.5), fine = collision_error_envelope(0.25),
               finer = collision_error_envelope(0.125);
  EXPECT_GT(coarse, 0.0);
  EXPECT_LT(coarse, 0.01);
  EXPECT_NEAR(coarse / fine, 4.0, 0.4) << coarse << " " << fine;  // second order: 1/4 per halving
  EXPECT_NEAR(fine / finer, 4.0, 0.4) << fine << " " << finer;
}

TEST(Conservation, ElasticGasEnergyStaysBoundedOver1e5Steps) {
  // 27 polydisperse spheres colliding chaotically (~10^4 collisions): the error stays at the
  // level of a few collisions' O(dt^2) excursions and does not drift away.
  const Scene s = elastic_gas();
  const double dt = 0.5 * Simulation(s).critical_time_step();
  EXPECT_LT(max_energy_error(s, dt, 100000), 0.01);
}

TEST(Conservation, ElasticGasReportsNoDissipation) {
  Simulation sim(elastic_gas());
  sim.run(20000);
  const Diagnostics d = sim.diagnostics();
  EXPECT_LT(std::abs(d.dissipated_work), 0.05 * d.total_energy);
  EXPECT_EQ(d.wall_work, 0.0);
}

TEST(Conservation, DiagnosticsLogRecordsEveryNSteps) {
  SimulationOptions o;
  o.diagnostics_interval = 500;
  Simulation sim(elastic_gas(), o);
  sim.run(2000);
  const auto& log = sim.diagnostics_log();
  ASSERT_EQ(log.size(), 5u);  // steps 0, 500, ..., 2000
  for (std::size_t k = 0; k < log.size(); ++k) {
    EXPECT_EQ(log[k].step, 500 * k);
    EXPECT_NEAR(log[k].total_energy, log[0].total_energy, 0.01 * log[0].total_energy);  // elastic gas
    EXPECT_EQ(log[k].particles, 27u);
  }
  EXPECT_EQ(log.back().total_energy, sim.diagnostics().total_energy);
}

TEST(Conservation, LinearMomentumIsConservedWithEverySubModelOn) {
  Scene s;
  s.domain = periodic_box(120e-6, true, true, true);
  s.gravity = Vec3::Zero();
  ContactLaw law;  // paper defaults: e = 0.4, mu = 0.4, cut-off on
  law.adhesion.surface_energy = 4e-4;
  law.normal.stiffness = 0.2;
  law.rolling.law = RollingLaw::viscous;
  law.rolling.viscous_coefficient = 2e-4;
  s.interactions = {law};
  s.particles = random_gas(s.domain, 40, 10e-6, 20e-6, 0.02, 2000.0, 11);
  Simulation sim(s);
  auto momentum = [&] {
    const auto p = sim.snapshot();
    Vec3 total = Vec3::Zero();
    double scale = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      const double m = mass_of(p.radius[i]);
      total += m * p.velocity[i];
      scale += m * p.velocity[i].norm();
    }
    return std::pair{total, scale};
  };
  const auto [p0, scale] = momentum();
  sim.run(5000);
  EXPECT_GT(sim.diagnostics().dissipated_work, 0.0);  // the scene does dissipate
  const auto [p1, scale1] = momentum();
  EXPECT_LT((p1 - p0).norm(), 1e-12 * scale) << "scale " << scale;
}

}  // namespace
}  // namespace recoat::test
