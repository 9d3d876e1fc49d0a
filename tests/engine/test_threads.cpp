// Determinism: a fixed thread count gives bitwise identical runs; 1 and 2 threads differ only
// by the summation order of pair forces, i.e. by round-off, amplified by the chaotic dynamics.
#include <gtest/gtest.h>

#include "scenes.hpp"

namespace recoat::test {
namespace {

// A tall box sorts along z (the particles span the most cells there); a wide one along its
// periodic x, whose wrap gives the last thread partners in the first thread's range.
enum class Box { tall, wide };

ParticleSnapshot settle(int threads, std::uint64_t steps, double gamma = 1e-4, bool skip_inactive_adhesion = true,
                        Box shape = Box::tall) {
  Scene s;
  s.domain = periodic_box(250e-6, true, true, false);
  if (shape == Box::tall) s.domain.hi.z() = 500e-6;
  else s.domain.hi.x() = 750e-6;  // 15 cells along x (counted half: 7.5) against 5 along z
  ContactLaw law;
  law.adhesion.surface_energy = gamma;
  law.rolling.law = RollingLaw::viscous;
  law.rolling.viscous_coefficient = 2e-4;
  s.interactions = {law};
  s.walls.push_back(floor_plane(0.0));
  s.particles = random_gas(s.domain, 400, 10e-6, 22e-6, 0.02, 0.0, 21);
  SimulationOptions o;
  o.threads = threads;
  o.skip_inactive_adhesion = skip_inactive_adhesion;
  Simulation sim(s, o);
  sim.run(steps);
  return sim.snapshot();
}

void expect_bitwise_equal(const ParticleSnapshot& a, const ParticleSnapshot& b) {
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.position[i], b.position[i]);
    EXPECT_EQ(a.velocity[i], b.velocity[i]);
    EXPECT_EQ(a.angular_velocity[i], b.angular_velocity[i]);
  }
}

TEST(Threads, SameThreadCountIsBitwiseReproducible) { expect_bitwise_equal(settle(2, 2000), settle(2, 2000)); }

TEST(Threads, SameThreadCountIsBitwiseReproducibleAcrossAPeriodicSortAxis) {
  expect_bitwise_equal(settle(2, 2000, 1e-4, true, Box::wide), settle(2, 2000, 1e-4, true, Box::wide));
}

double worst_position_difference(const ParticleSnapshot& a, const ParticleSnapshot& b) {
  EXPECT_EQ(a.size(), b.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    worst = std::max(worst, (a.position[i] - b.position[i]).norm());
  return worst;
}

TEST(Threads, OneAndTwoThreadsAgreeWithinRoundOff) {
  // Stated tolerance: after 500 steps of a colliding, adhesive heap, positions agree to 1e-13 m
  // (1e-8 of a radius).
  EXPECT_LT(worst_position_difference(settle(1, 500), settle(2, 500)), 1e-13);
}

TEST(Threads, OneAndTwoThreadsAgreeWithinRoundOffAcrossAPeriodicSortAxis) {
  // The same with storage sorted along periodic x: the pairs across its wrap put forces on the
  // first thread's particles from the second thread's band below its range. A force lost or
  // added twice there would move particles by far more than round-off.
  const auto a = settle(1, 500, 1e-4, true, Box::wide), b = settle(2, 500, 1e-4, true, Box::wide);
  EXPECT_LT(worst_position_difference(a, b), 1e-13);
}

TEST(Threads, CompiledOutAdhesionChangesNothing) {
  // At gamma = 0 the adhesion kernel adds exactly zero: skipping it must not change a bit.
  const auto a = settle(2, 1000, 0.0, true), b = settle(2, 1000, 0.0, false);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a.position[i], b.position[i]);
    EXPECT_EQ(a.angular_velocity[i], b.angular_velocity[i]);
  }
}

}  // namespace
}  // namespace recoat::test
