// Each kind's plan (the time step and the bounds the server's cost limits use) against the run
// it plans; the recoating plan is tested with the process in test_recoating.cpp.
#include <gtest/gtest.h>

#include <cmath>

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
