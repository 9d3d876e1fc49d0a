// Sleeping particles (SleepOptions): a settled bed falls asleep and does not move while asleep;
// a moving wall wakes what it approaches and the disturbed bed sleeps again; a settled bed
// computed with sleeping matches one computed without, to a small fraction of a radius.
#include <gtest/gtest.h>

#include <algorithm>

#include "scenes.hpp"

namespace recoat::test {
namespace {

Scene bed_scene() {
  Scene s;
  s.domain = periodic_box(250e-6, true, true, false);
  s.domain.hi.z() = 600e-6;
  ContactLaw law;  // friction 0.4 with history, adhesion gamma_0
  law.adhesion.surface_energy = 1e-4;
  s.interactions = {law};
  s.walls.push_back(floor_plane(0.0));
  // A plough parked above the bed, lowered into it later.
  s.walls.push_back(Wall{"plough", Box{Vec3(50e-6, -1e-3, 400e-6), Vec3(70e-6, 1e-3, 500e-6)}, Vec3::Zero(), 0});
  Domain below = s.domain;  // the powder starts below the plough
  below.hi.z() = 300e-6;
  s.particles = random_gas(below, 300, 10e-6, 22e-6, 0.0, 0.0, 5);
  return s;
}

SimulationOptions sleepy(bool on) {
  SimulationOptions o;
  o.threads = 1;
  o.sleep.enabled = on;
  return o;
}

double mean_height(const ParticleSnapshot& s) {
  double z = 0;
  for (const auto& x : s.position) z += x.z();
  return z / double(s.size());
}

TEST(Sleep, SettledBedFallsAsleepAndSleepersDoNotMove) {
  Simulation sim(bed_scene(), sleepy(true));
  sim.run(40000);
  const Diagnostics d = sim.diagnostics();
  EXPECT_GT(d.asleep, 270u) << "of 300";
  // Asleep throughout: v = 0 at every look, 50 steps apart (falling asleep again takes a
  // window of calm, 130 steps here, so a sleeper woken in between would show).
  const ParticleSnapshot a = sim.snapshot();
  std::vector<bool> slept(a.size(), true);
  for (int look = 0; look < 40; ++look) {
    sim.run(50);
    const ParticleSnapshot c = sim.snapshot();
    for (std::size_t i = 0; i < a.size(); ++i) slept[i] = slept[i] && a.velocity[i].isZero(0) && c.velocity[i].isZero(0);
  }
  const ParticleSnapshot b = sim.snapshot();
  std::size_t unmoved = 0;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (slept[i]) {
      EXPECT_EQ(a.position[i], b.position[i]) << "sleeper " << a.id[i] << " moved";
      ++unmoved;
    }
  EXPECT_GT(unmoved, 250u);
}

TEST(Sleep, MovingWallWakesWhatItApproachesAndTheBedSleepsAgain) {
  Simulation sim(bed_scene(), sleepy(true));
  sim.run(40000);
  const std::uint64_t asleep_before = sim.diagnostics().asleep;
  ASSERT_GT(asleep_before, 270u);
  // Lower the plough into the bed (about 150 um deep) and drive it sideways.
  const std::size_t plough = 1;
  const double dz = 400e-6 - 90e-6;
  sim.set_wall_velocity(plough, Vec3(0, 0, -0.05));
  sim.run(static_cast<std::uint64_t>(dz / 0.05 / sim.time_step()));
  sim.set_wall_velocity(plough, Vec3(0.02, 0, 0));
  sim.run(2000);  // 150 um
  const std::uint64_t asleep_during = sim.diagnostics().asleep;
  EXPECT_LT(asleep_during, asleep_before - 30) << "the plough woke nothing";
  EXPECT_GT(sim.diagnostics().max_speed, 1e-3);
  sim.set_wall_velocity(plough, Vec3::Zero());
  sim.run(40000);
  EXPECT_GT(sim.diagnostics().asleep, asleep_during + 30) << "the bed did not fall asleep again";
}

TEST(Sleep, SettledBedMatchesTheBedWithoutSleeping) {
  Simulation on(bed_scene(), sleepy(true)), off(bed_scene(), sleepy(false));
  on.run(40000);
  off.run(40000);
  const ParticleSnapshot a = on.snapshot(), b = off.snapshot();
  ASSERT_EQ(a.size(), b.size());
  // Settling is chaotic, so particles do not end where they would have; the bed does: its mean
  // height agrees to 2 %, its top to one largest radius.
  EXPECT_NEAR(mean_height(a), mean_height(b), 0.02 * mean_height(b));
  double top_a = 0, top_b = 0;
  for (std::size_t i = 0; i < a.size(); ++i) top_a = std::max(top_a, a.position[i].z()), top_b = std::max(top_b, b.position[i].z());
  EXPECT_NEAR(top_a, top_b, 22e-6);  // within one largest radius
}

TEST(Sleep, GravityChangeWakesEveryone) {
  Simulation sim(bed_scene(), sleepy(true));
  sim.run(40000);
  ASSERT_GT(sim.diagnostics().asleep, 0u);
  sim.set_gravity(Vec3(0, 0, -2 * 9.81));
  EXPECT_EQ(sim.diagnostics().asleep, 0u);
}

TEST(Sleep, BadOptionsAreRefusedByName) {
  SimulationOptions o = sleepy(true);
  o.sleep.speed = 0;
  try {
    Simulation sim(bed_scene(), o);
    FAIL() << "accepted sleep.speed = 0";
  } catch (const InvalidScene& e) {
    ASSERT_FALSE(e.errors().empty());
    EXPECT_EQ(e.errors()[0].field, "numerics.sleep.speed");
  }
}

}  // namespace
}  // namespace recoat::test
