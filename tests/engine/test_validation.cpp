// A bad scene is refused before any work, with every error named by field, value and range.
#include <gtest/gtest.h>

#include <algorithm>

#include "scenes.hpp"

namespace recoat::test {
namespace {

bool has_field(const std::vector<FieldError>& errors, const std::string& field) {
  return std::any_of(errors.begin(), errors.end(), [&](const FieldError& e) { return e.field == field; });
}

TEST(Validation, ListsEveryBadFieldAtOnce) {
  Scene s = empty_scene();
  s.materials[0].density = -1;
  s.interactions[0].normal.restitution = 1.5;
  s.interactions[0].adhesion.surface_energy = 1e-4;
  s.interactions[0].adhesion.cutoff_force_fraction = 2.0;
  s.particles = {sphere(0, Vec3(0, 0, 0), -1e-6), sphere(0, Vec3(0, 0, 1.0), 1e-5)};
  s.particles[0].velocity.x() = NAN;
  s.walls.push_back(floor_plane(0.0, 3));
  const auto errors = validate(s, {});
  for (const char* f : {"materials[0].density", "interactions[0].normal.restitution",
                        "interactions[0].adhesion.cutoff_force_fraction", "particles[0].radius",
                        "particles[0].velocity", "particles[1].id", "particles[1].position", "walls[0].interaction"})
    EXPECT_TRUE(has_field(errors, f)) << f;
  EXPECT_THROW(Simulation{s}, InvalidScene);
}

TEST(Validation, ErrorStatesAllowedRange) {
  Scene s = empty_scene();
  s.particles = {sphere(0, Vec3(0, 0, 0), 1e-5)};
  s.interactions[0].normal.stiffness = 0.0;
  try {
    Simulation sim(s);
    FAIL();
  } catch (const InvalidScene& e) {
    ASSERT_EQ(e.errors().size(), 1u);
    EXPECT_EQ(e.errors()[0].field, "interactions[0].normal.stiffness");
    EXPECT_EQ(e.errors()[0].allowed, "> 0 and finite");
    EXPECT_EQ(e.errors()[0].value, "0");
  }
}

TEST(Validation, PeriodicBoxTooSmallAndGravityAlongPeriodicAxis) {
  Scene s;
  s.domain = periodic_box(60e-6, true, true, false);
  s.gravity = Vec3(1.0, 0, -9.81);
  s.particles = {sphere(0, Vec3(30e-6, 30e-6, 30e-6), 20e-6)};
  const auto errors = validate(s, {});
  EXPECT_TRUE(has_field(errors, "gravity.x"));
  s.gravity = Vec3(0, 0, -9.81);
  const auto later = validate(s, {});
  EXPECT_TRUE(has_field(later, "domain.hi.x"));
  EXPECT_TRUE(has_field(later, "domain.hi.y"));
}

TEST(Validation, SinkMustHaveVolumeAlongTheNonPeriodicDirections) {
  Scene s = empty_scene();
  s.particles = {sphere(0, Vec3::Zero(), 10e-6)};
  s.domain.sinks.push_back(Box{Vec3(0, 0, 1e-4), Vec3(1e-4, 1e-4, 1e-4)});  // flat in z
  const auto errors = validate(s, {});
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].field, "domain.sinks[0].hi");
  s.domain.sinks[0].hi.z() = 2e-4;
  EXPECT_TRUE(validate(s, {}).empty());
}

TEST(Validation, EmptySceneNeedsParticles) {
  EXPECT_TRUE(has_field(validate(empty_scene(), {}), "particles"));
}

}  // namespace
}  // namespace recoat::test
