// The JSON spec: defaults reproduce the paper's reference case; every bad field is reported by
// its JSON path with the allowed range; unknown fields (typos) are refused.
#include <gtest/gtest.h>

#include <algorithm>

#include "recoat/spec_json.hpp"

namespace recoat {
namespace {

using nlohmann::json;

std::vector<FieldError> errors_of(const json& j) {
  try {
    parse_recoating_spec(j);
  } catch (const InvalidScene& e) {
    return e.errors();
  }
  return {};
}

const FieldError* find(const std::vector<FieldError>& e, const std::string& field) {
  auto it = std::find_if(e.begin(), e.end(), [&](const FieldError& f) { return f.field == field; });
  return it == e.end() ? nullptr : &*it;
}

TEST(SpecJson, EmptySpecIsThePaperReferenceCase) {
  const RecoatingSpec s = parse_recoating_spec(json::object());
  EXPECT_EQ(s.material.density, 4430);
  EXPECT_EQ(s.size_distribution.median_diameter, 34e-6);
  EXPECT_EQ(s.size_distribution.sigma, 0.3076);
  EXPECT_EQ(s.particle_particle.adhesion.surface_energy, 1e-4);
  EXPECT_EQ(s.particle_particle.adhesion.hamaker, 40e-20);
  EXPECT_EQ(s.particle_particle.normal.stiffness, 0.05);
  EXPECT_EQ(s.particle_particle.normal.restitution, 0.4);
  EXPECT_EQ(s.particle_particle.tangential.friction, 0.4);
  EXPECT_EQ(s.bed_length, 5e-3);
  EXPECT_EQ(s.bed_width, 1e-3);
  EXPECT_EQ(s.nominal_thickness, 150e-6);  // 3 d_max,0
  EXPECT_EQ(s.blade_gap, 10e-6);           // d_min / 2
  EXPECT_EQ(s.blade_speed, 10e-3);
  ASSERT_TRUE(s.particle_substrate && s.particle_blade);
  EXPECT_EQ(s.particle_substrate->adhesion.surface_energy, 1e-4);  // walls copy the particle values
  EXPECT_EQ(s.particle_blade->tangential.friction, 0.4);
}

TEST(SpecJson, StiffnessFollowsSurfaceEnergyUnlessGiven) {
  EXPECT_EQ(parse_recoating_spec({{"contact", {{"surface_energy", 4e-4}}}}).particle_particle.normal.stiffness, 0.2);
  EXPECT_EQ(parse_recoating_spec({{"contact", {{"surface_energy", 0.25e-4}}}}).particle_particle.normal.stiffness, 0.05);
  EXPECT_EQ(parse_recoating_spec({{"contact", {{"surface_energy", 4e-4}, {"stiffness", 0.8}}}})
                .particle_particle.normal.stiffness,
            0.8);
  // The blade and substrate share the particle stiffness; their own adhesion is separate.
  const RecoatingSpec s = parse_recoating_spec({{"contact", {{"surface_energy", 4e-4}}}, {"blade", {{"surface_energy", 0}}}});
  EXPECT_EQ(s.particle_blade->normal.stiffness, 0.2);
  EXPECT_EQ(s.particle_blade->adhesion.surface_energy, 0.0);
}

TEST(SpecJson, EachKindOfBadFieldHasItsOwnError) {
  const auto e = errors_of({{"contact", {{"restitution", 1.5}, {"friction", "high"}}},
                            {"bed", {{"length", -1}, {"lenght", 2}}},
                            {"powder", {{"particles", 2.5}}},
                            {"blade", {{"rolling", {{"law", "magic"}}}}},
                            {"kind", "packing"}});
  ASSERT_NE(find(e, "contact.restitution"), nullptr);
  EXPECT_EQ(find(e, "contact.restitution")->allowed, "[0, 1]");
  ASSERT_NE(find(e, "contact.friction"), nullptr);
  EXPECT_EQ(find(e, "contact.friction")->allowed, "a number");
  ASSERT_NE(find(e, "bed.length"), nullptr);
  EXPECT_NE(find(e, "bed.length")->allowed.find("m"), std::string::npos);  // unit named
  ASSERT_NE(find(e, "bed.lenght"), nullptr);
  EXPECT_NE(find(e, "bed.lenght")->allowed.find("unknown field"), std::string::npos);
  ASSERT_NE(find(e, "powder.particles"), nullptr);
  ASSERT_NE(find(e, "blade.rolling.law"), nullptr);
  ASSERT_NE(find(e, "kind"), nullptr);
  EXPECT_EQ(e.size(), 7u);
}

TEST(SpecJson, SyntaxErrorIsReportedAsDocumentError) {
  try {
    parse_recoating_spec_text("{\"bed\": ");
    FAIL();
  } catch (const InvalidScene& e) {
    EXPECT_EQ(e.errors().at(0).field, "(document)");
  }
}

TEST(SpecJson, CrossFieldChecksComeFromTheEngine) {
  const auto e = errors_of({{"bed", {{"nominal_thickness", 5e-6}}}, {"blade", {{"gap", 0}}}});
  EXPECT_NE(find(e, "nominal_thickness"), nullptr);
}

TEST(SpecJson, MetricsDocumentHasTheAgreedKeys) {
  RecoatingResult r;
  r.metrics = measure_layer({}, {}, LayerMetricsOptions{});
  const json j = metrics_json(r, {12.5, 2});
  for (const char* k : {"packing_fraction", "packing_fraction_nominal", "layer_height", "sublayers",
                        "empty_bin_fraction", "reservoir_packing_fraction", "particles", "run"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_TRUE(j["layer_height"].contains("mean_over_nominal"));
  EXPECT_EQ(j["run"]["wall_time"], 12.5);
  EXPECT_EQ(j["run"]["threads"], 2);
  for (const char* k : {"total", "in_layer", "overflow", "lost"}) EXPECT_TRUE(j["particles"].contains(k)) << k;
  EXPECT_TRUE(j["particles"]["lost_particles"].is_array());
  EXPECT_TRUE(j["particles"]["lost_particles"].empty());
}

TEST(SpecJson, LostParticlesAreListedWhereTheyLeftUpToAHundred) {
  RecoatingResult r;
  r.metrics = measure_layer({}, {}, LayerMetricsOptions{});
  for (std::uint64_t id = 0; id < 130; ++id)
    r.lost_particles.push_back({id, Vec3(-1.4e-3, 1e-4, 6.5e-4 + 1e-6 * double(id)), Vec3(-0.1, 0.0, -0.01), 1.2e-5, 0.19});
  r.particles_lost = r.lost_particles.size();
  const json j = metrics_json(r, {1.0, 1});
  EXPECT_EQ(j["particles"]["lost"], 130);
  const json& lost = j["particles"]["lost_particles"];
  ASSERT_EQ(lost.size(), 100u);  // the count says how many more there were
  EXPECT_EQ(lost[7]["id"], 7);
  EXPECT_EQ(lost[7]["time"], 0.19);
  ASSERT_EQ(lost[7]["position"].size(), 3u);
  EXPECT_DOUBLE_EQ(lost[7]["position"][2].get<double>(), 6.5e-4 + 7e-6);
  EXPECT_EQ(lost[7]["velocity"], json({-0.1, 0.0, -0.01}));
}

}  // namespace
}  // namespace recoat
