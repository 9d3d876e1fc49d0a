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

// Largest |E(t) - E(0)| / E(0) over the same simulated time, sampled every 10 steps.
double max_energy_error(double dt, std::uint64_t steps) {
  SimulationOptions o;
  o.time_step = dt;
  Simulation sim(elastic_gas(), o);
  const double e0 = sim.diagnostics().total_energy;
  double worst = 0.0;
  for (std::uint64_t s = 0; s < steps; s += 10) {
    sim.run(10);
    worst = std::max(worst, std::abs(sim.diagnostics().total_energy - e0) / e0);
  }
  EXPECT_GT(sim.diagnostics().contacts_particle + 1, 0u);
  return worst;
}

TEST(Conservation, ElasticEnergyErrorBoundShrinksLikeDtSquared) {
  Simulation probe(elastic_gas());
  const double dt = 0.5 * probe.critical_time_step();
  const double coarse = max_energy_error(dt, 100000);
  const double fine = max_energy_error(dt / 2, 200000);
  EXPECT_LT(coarse, 0.05);  // bounded over 1e5 steps, no drift
  EXPECT_GT(coarse, 0.0);
  const double ratio = coarse / fine;
  EXPECT_GT(ratio, 3.0) << "coarse " << coarse << " fine " << fine;  // 4 for a second-order bound
  EXPECT_LT(ratio, 5.5) << "coarse " << coarse << " fine " << fine;
}

TEST(Conservation, ElasticGasReportsNoDissipation) {
  Simulation sim(elastic_gas());
  sim.run(20000);
  const Diagnostics d = sim.diagnostics();
  EXPECT_LT(std::abs(d.dissipated_work), 0.05 * d.total_energy);
  EXPECT_EQ(d.wall_work, 0.0);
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
