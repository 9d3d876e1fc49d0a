// Each kind's plan (the time step and the bounds the server's cost limits use) against the run
// it plans; the recoating plan is tested with the process in test_recoating.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "recoat/custom_run.hpp"
#include "recoat/packing_run.hpp"
#include "scenes.hpp"

namespace recoat {
namespace {

TEST(RunPlan, PackingPlanBoundsASettleThatNeverSettles) {
  PackingSpec s;
  s.particles = 200;
  s.box_length = s.box_width = 0.3e-3;
  s.settle_speed = 1e-12;
  s.max_settle_time = 3e-3;
  const RunPlan plan = plan_packing(s);
  const PackingResult r = run_packing(s);
  EXPECT_EQ(r.time_step, plan.time_step);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_GE(double(r.steps), std::floor(s.max_settle_time / plan.time_step));
  EXPECT_LE(double(r.steps), plan.max_steps);
  EXPECT_LE(r.simulated_time, plan.max_simulated_time);
}

// A powder placed at rest on its grid is slow before it falls: progress starts at 0 (it once
// read 99 % from the first report to the last) and climbs as the fallen powder calms down.
TEST(RunPlan, PackingProgressStartsAtZeroAndClimbsAsThePowderSettles) {
  PackingSpec s;
  s.particles = 200;
  s.box_length = s.box_width = 0.3e-3;
  std::vector<double> seen;
  const PackingResult r = run_packing(s, [&](double f) { seen.push_back(f); return true; });
  ASSERT_TRUE(r.warnings.empty());
  ASSERT_GE(seen.size(), 3u);
  EXPECT_EQ(seen.front(), 0.0);
  EXPECT_EQ(seen.back(), 1.0);
  // Somewhere on the way it read neither "not begun" nor "done".
  EXPECT_TRUE(std::any_of(seen.begin(), seen.end(), [](double f) { return f > 0.05 && f < 0.95; }));
}

TEST(RunPlan, CustomPlanIsTheRunsOwnStepCount) {
  CustomSpec c;
  c.scene = test::empty_scene();
  c.scene.particles = {test::sphere(0, Vec3(-30e-6, 0, 0), 20e-6, Vec3(0.1, 0, 0)),
                       test::sphere(1, Vec3(30e-6, 0, 0), 20e-6, Vec3(-0.1, 0, 0))};
  c.duration = 1e-3;
  const RunPlan plan = plan_custom(c);
  const CustomResult r = run_custom(c);
  EXPECT_EQ(r.time_step, plan.time_step);
  EXPECT_EQ(double(r.steps), plan.max_steps);
  // A step the spec sets is the step planned, and a bad scene is refused by the plan.
  c.options.time_step = 1e-15;
  EXPECT_EQ(plan_custom(c).time_step, 1e-15);
  EXPECT_NEAR(plan_custom(c).max_steps, 1e12, 1.0);
  c.scene.particles[0].radius = -1;
  EXPECT_THROW(plan_custom(c), InvalidScene);
}

}  // namespace
}  // namespace recoat
