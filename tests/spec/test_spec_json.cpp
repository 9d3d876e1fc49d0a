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

// Sleeping is on by default in recoating runs only (its error at the paper's scale: bench/README.md);
// packing and custom runs keep the engine's default, off; a spec can switch it either way.
TEST(SpecJson, SleepingIsOnByDefaultInRecoatingRunsOnly) {
  EXPECT_TRUE(parse_recoating_spec(json::object()).options.sleep.enabled);
  EXPECT_FALSE(parse_recoating_spec({{"numerics", {{"sleep", {{"enabled", false}}}}}}).options.sleep.enabled);
  EXPECT_FALSE(parse_packing_spec({{"kind", "packing"}}).options.sleep.enabled);
  EXPECT_TRUE(parse_packing_spec({{"kind", "packing"}, {"numerics", {{"sleep", {{"enabled", true}}}}}}).options.sleep.enabled);
  const json custom = json::parse(R"({"kind": "custom", "particles": [{"radius": 1e-5}], "duration": 1e-4})");
  EXPECT_FALSE(parse_custom_spec(custom).options.sleep.enabled);
  EXPECT_FALSE(SimulationOptions{}.sleep.enabled);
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

// The first error of parse_json_document(text), or none.
FieldError json_error(const std::string& text) {
  try {
    parse_json_document(text);
  } catch (const InvalidScene& e) {
    EXPECT_EQ(e.errors().size(), 1u);
    return e.errors().at(0);
  }
  return {};
}

TEST(SpecJson, DuplicateKeysAreNamedByTheirPath) {
  EXPECT_EQ(json_error(R"({"kind": "recoating", "kind": "packing"})").field, "kind");
  EXPECT_EQ(json_error(R"({"powder": {"seed": 1, "particles": 9, "seed": 2}})").field, "powder.seed");
  EXPECT_EQ(json_error(R"({"walls": [{"name": "a"}, {"name": "b", "shape": {}, "name": "c"}]})").field, "walls[1].name");
  EXPECT_EQ(json_error(R"({"p": [[1, 2], [3, {"x": 1, "x": 2}]]})").field, "p[1][1].x");
  // the same key in two objects, or in nested ones, is no duplicate
  EXPECT_NO_THROW(parse_json_document(R"({"a": {"x": 1}, "b": {"x": 2, "c": {"x": 3}}, "x": [{"x": 1}, {"x": 2}]})"));
  EXPECT_EQ(parse_json_document(R"({"a": [1, {"b": 2}], "c": 3})")["c"], 3);
}

// JSON allows an empty key; an error about one names it "" rather than nothing (fuzz_spec found it).
TEST(SpecJson, AnEmptyKeyIsNamedAsQuotes) {
  const auto e = errors_of(json::parse(R"({"": 1, "powder": {"": 2}})"));
  EXPECT_NE(find(e, "\"\""), nullptr);
  EXPECT_NE(find(e, "powder.\"\""), nullptr);
  EXPECT_EQ(json_error(R"({"a": {"": 1, "": 2}})").field, "a.\"\"");
}

TEST(SpecJson, NumbersBeyondADoubleAreNamedByTheirPath) {
  EXPECT_EQ(json_error(R"({"powder": {"particles": 1e999}})").field, "powder.particles");
  EXPECT_EQ(json_error(R"({"particles": [{"radius": 1}, {"radius": -1e400}]})").field, "particles[1].radius");
  EXPECT_EQ(json_error("1e999").field, "(document)");
}

TEST(SpecJson, SyntaxErrorsGiveLineAndColumnNotTheLibrarysWords) {
  const FieldError e = json_error("{\"bed\":\n  {\"length\": }}");
  EXPECT_EQ(e.field, "(document)");
  EXPECT_NE(e.value.find("line 2, column 14"), std::string::npos) << e.value;
  // Invalid UTF-8 is refused, and the error itself is valid UTF-8 (it is sent back as JSON).
  const FieldError u = json_error("{\"name\": \"\xff\xfe\"}");
  EXPECT_EQ(u.field, "(document)");
  for (const std::string& s : {u.field, u.value, u.allowed}) {
    EXPECT_EQ(s.find("json.exception"), std::string::npos) << s;
    EXPECT_NO_THROW(nlohmann::json(s).dump()) << s;
  }
}

// What the custom schema requires is required by the parser too, not left to a later plan
// (fuzz_spec found a custom spec without "duration" that parsed with duration 0).
// Two fields that would each set the dose: one is refused, by name.
TEST(SpecJson, ADoseAndDoseLayersTogetherAreRefused) {
  const json base = json::parse(R"({"kind": "recoating", "process": {"dose_layers": 2.5}})");
  EXPECT_EQ(parse_recoating_spec(base).dose_layers, 2.5);
  json both = base;
  both["process"]["dose"] = 2e-4;
  try {
    parse_recoating_spec(both);
    FAIL() << "a spec with both was taken";
  } catch (const InvalidScene& e) {
    ASSERT_EQ(e.errors().size(), 1u);
    EXPECT_EQ(e.errors()[0].field, "process.dose_layers");
    EXPECT_NE(e.errors()[0].allowed.find("process.dose 0"), std::string::npos) << e.errors()[0].allowed;
  }
}

TEST(SpecJson, ACustomSpecsRequiredFieldsAreNamedWhenMissing) {
  const json valid = json::parse(R"({"kind": "custom", "particles": [{"radius": 1e-5}], "duration": 1e-4})");
  EXPECT_EQ(parse_custom_spec(valid).duration, 1e-4);
  auto errors = [](const json& j) {
    try {
      parse_custom_spec(j);
    } catch (const InvalidScene& e) {
      return e.errors();
    }
    return std::vector<FieldError>{};
  };
  json no_duration = valid;
  no_duration.erase("duration");
  json null_duration = valid;
  null_duration["duration"] = nullptr;
  json no_radius = valid;
  no_radius["particles"][0].erase("radius");
  json no_particles = valid;
  no_particles.erase("particles");
  for (const auto& [spec, field] : {std::pair{no_duration, "duration"}, std::pair{null_duration, "duration"},
                                    std::pair{no_radius, "particles[0].radius"}, std::pair{no_particles, "particles"}}) {
    const auto e = errors(spec);
    ASSERT_EQ(e.size(), 1u) << spec.dump();
    EXPECT_EQ(e[0].field, field);
    EXPECT_NE(e[0].allowed.find(field == std::string("particles") ? "particle" : "required"), std::string::npos)
        << e[0].allowed;
  }
}

TEST(SpecJson, CrossFieldChecksComeFromTheEngine) {
  const auto e = errors_of({{"bed", {{"nominal_thickness", 5e-6}}}, {"blade", {{"gap", 0}}}});
  EXPECT_NE(find(e, "bed.nominal_thickness"), nullptr);
}

TEST(SpecJson, MetricsDocumentHasTheAgreedKeys) {
  RecoatingResult r;
  r.metrics = measure_layer({}, {}, LayerMetricsOptions{});
  const json j = metrics_json(r, {12.5, 2});
  for (const char* k : {"packing_fraction", "packing_fraction_nominal", "layer_height", "sublayers",
                        "empty_bin_fraction", "bare_substrate_fraction", "resolution", "reservoir_packing_fraction",
                        "particles", "run"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_TRUE(j["layer_height"].contains("mean_over_nominal"));
  // The resolutions the layer was measured at, so that a reader can tell which numbers it holds.
  const LayerMetricsOptions defaults;
  EXPECT_EQ(j["resolution"]["ray_spacing"], defaults.ray_spacing);
  EXPECT_EQ(j["resolution"]["profile_cell"], defaults.profile_cell);
  EXPECT_EQ(j["resolution"]["bin_size"], defaults.bin_size);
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
