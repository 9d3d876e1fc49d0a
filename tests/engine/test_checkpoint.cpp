// Checkpoints: a Simulation restored from save_state() continues bit for bit as the saved one,
// through everything that carries history (contact springs, rolling springs, sleep counters,
// particles on their way out, a moving wall, the threads' split), and damaged or foreign
// bytes are refused without touching the simulation.
#include <gtest/gtest.h>

#include "scenes.hpp"

namespace recoat::test {
namespace {

// A heap on a floor, pushed by a box wall moving along x, with adhesion, friction, the rolling
// spring and sleeping all on; a few particles thrown upwards leave through the open top.
Scene pushed_heap(RollingLaw rolling = RollingLaw::spring) {
  Scene s;
  s.domain = periodic_box(300e-6, true, true, false);
  s.domain.hi.z() = 400e-6;
  ContactLaw law;
  law.adhesion.surface_energy = 1e-4;
  law.rolling.law = rolling;
  law.rolling.friction = 0.1;
  law.rolling.viscous_coefficient = 2e-4;
  s.interactions = {law};
  s.walls.push_back(floor_plane(0.0));
  s.walls.push_back(Wall{"blade", Box{Vec3(0, -1e-3, 20e-6), Vec3(40e-6, 1e-3, 1e-3)}, Vec3(0.02, 0, 0), 0});
  Domain gas = s.domain;
  gas.lo.z() = 25e-6;
  gas.hi.z() = 200e-6;
  gas.lo.x() = 60e-6;  // clear of the blade
  s.particles = random_gas(gas, 300, 10e-6, 22e-6, 0.02, 0.0, 5);
  // Thrown up at different speeds: they leave through the top at different steps.
  for (std::size_t i = 0; i < 10; ++i) s.particles[i].velocity = Vec3(0, 0, 0.09 + 0.01 * double(i));
  return s;
}

SimulationOptions options(int threads) {
  SimulationOptions o;
  o.threads = threads;
  o.sleep.enabled = true;  // loose thresholds: particles fall asleep and are woken within the run
  o.sleep.speed = 0.02;
  o.sleep.acceleration = 50.0;
  o.sleep.window = 1e-4;
  o.diagnostics_interval = 200;
  return o;
}

void expect_same_run(const Simulation& a, const Simulation& b) {
  const ParticleSnapshot sa = a.snapshot(), sb = b.snapshot();
  ASSERT_EQ(sa.size(), sb.size());
  for (std::size_t i = 0; i < sa.size(); ++i) {
    EXPECT_EQ(sa.id[i], sb.id[i]);
    EXPECT_EQ(sa.position[i], sb.position[i]) << "particle " << sa.id[i];
    EXPECT_EQ(sa.velocity[i], sb.velocity[i]);
    EXPECT_EQ(sa.angular_velocity[i], sb.angular_velocity[i]);
    EXPECT_EQ(sa.force[i], sb.force[i]);
  }
  const Diagnostics da = a.diagnostics(), db = b.diagnostics();
  EXPECT_EQ(da.step, db.step);
  EXPECT_EQ(da.time, db.time);
  EXPECT_EQ(da.total_energy, db.total_energy);
  EXPECT_EQ(da.dissipated_work, db.dissipated_work);
  EXPECT_EQ(da.wall_work, db.wall_work);
  EXPECT_EQ(da.neighbor_rebuilds, db.neighbor_rebuilds);
  EXPECT_EQ(da.asleep, db.asleep);
  EXPECT_EQ(a.removed().size(), b.removed().size());
  EXPECT_EQ(a.diagnostics_log().size(), b.diagnostics_log().size());
  const OverlapPeak pa = a.overlap_peak(), pb = b.overlap_peak();
  EXPECT_EQ(pa.relative, pb.relative);
  EXPECT_EQ(pa.step, pb.step);
  EXPECT_EQ(pa.particle_id, pb.particle_id);
  EXPECT_EQ(pa.partner_id, pb.partner_id);
  EXPECT_EQ(pa.wall, pb.wall);
  for (std::size_t w = 0; w < a.wall_count(); ++w) {
    EXPECT_EQ(std::get<Box>(a.wall(1).shape).lo, std::get<Box>(b.wall(1).shape).lo);
    EXPECT_EQ(a.wall_force(w), b.wall_force(w));
  }
}

// Saved inside a run() callback, as a process stage does, and at a whole run's end.
void check_continuation(int threads, RollingLaw rolling = RollingLaw::spring) {
  const Scene scene = pushed_heap(rolling);
  constexpr std::uint64_t kSteps = 3000, kAt = 1500;
  Simulation straight(scene, options(threads));
  std::string state;
  straight.run(kSteps, [&](const Progress& p) {
    if (p.step == kAt) state = straight.save_state();
    return true;
  }, 500);
  ASSERT_FALSE(state.empty());
  EXPECT_GT(straight.removed().size(), 0u) << "the scene must lose particles across the checkpoint";

  Simulation resumed(scene, options(threads));
  resumed.restore_state(state);
  EXPECT_EQ(resumed.steps_done(), kAt);
  resumed.run(kSteps - kAt, {}, 500);
  expect_same_run(straight, resumed);
  EXPECT_EQ(resumed.threads(), threads);
  EXPECT_GT(straight.diagnostics().asleep, 0u) << "the scene must have sleepers (their counters are history)";
}

TEST(Checkpoint, RestoredRunIsBitwiseTheStraightRunOneThread) { check_continuation(1); }
TEST(Checkpoint, RestoredRunIsBitwiseTheStraightRunTwoThreads) { check_continuation(2); }
// The viscous rolling law's damping sums have spill bands of their own, sized from the restored split.
TEST(Checkpoint, RestoredViscousRollingRunIsBitwiseTheStraightRunTwoThreads) { check_continuation(2, RollingLaw::viscous); }

TEST(Checkpoint, SavedBetweenRunsToo) {
  const Scene scene = pushed_heap();
  Simulation a(scene, options(1));
  a.run(700);
  const std::string state = a.save_state();
  a.run(900);
  Simulation b(scene, options(1));
  b.restore_state(state);
  b.run(900);
  expect_same_run(a, b);
}

TEST(Checkpoint, DamagedOrForeignStatesAreRefusedAndChangeNothing) {
  const Scene scene = pushed_heap();
  Simulation a(scene, options(1));
  a.run(400);
  const std::string state = a.save_state();

  Simulation fresh(scene, options(1)), untouched(scene, options(1));
  for (std::size_t cut : {std::size_t{0}, std::size_t{7}, state.size() / 2, state.size() - 1})
    EXPECT_THROW(fresh.restore_state(std::string_view(state).substr(0, cut)), std::invalid_argument) << cut;
  std::string longer = state + "x";
  EXPECT_THROW(fresh.restore_state(longer), std::invalid_argument);
  std::string flipped = state;
  flipped[8] ^= 0x40;  // the fingerprint's particle count
  EXPECT_THROW(fresh.restore_state(flipped), std::invalid_argument);
  fresh.run(400);
  untouched.run(400);
  expect_same_run(fresh, untouched);

  Simulation other_threads(scene, options(2));
  EXPECT_THROW(other_threads.restore_state(state), std::invalid_argument);
  Scene smaller = scene;
  smaller.particles.pop_back();
  Simulation other_scene(smaller, options(1));
  EXPECT_THROW(other_scene.restore_state(state), std::invalid_argument);
}

}  // namespace
}  // namespace recoat::test
