// The recoating spec's schema (the wire format) against what the code does with it.
// - The settled-bed key: every field of the schema is changed in turn, and the key must change
//   exactly for the fields the first settle depends on. A new spec field that the key leaves out
//   fails here unless it is added to the short list of fields the first settle ignores; and each
//   field on that list is checked to leave the settled bed bit for bit the same.
// - Error paths: every error the parser, the engine's cross-field checks and the plan report
//   names a field the schema has.
// - Defaults: a spec that sets a field to its schema default is the spec that leaves it out
//   (the defaults live in the engine's structs; the schema must say the same).
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "recoat/spec_json.hpp"

namespace recoat {
namespace {

using nlohmann::json;

// The fields the first settle (the reservoir alone, until the dose) does not depend on. The
// blade's thickness is the reservoir wall's, but only its face inside the reservoir is reached.
const std::set<std::string> kNotInTheFirstSettle = {
    "kind", "version", "name", "description",
    "bed.length", "bed.nominal_thickness", "bed.overflow_length",
    "process.dose", "process.dose_layers", "process.piston_speed", "process.blade_travel_past_bed",
    "output.stage_snapshots", "output.snapshot_interval"};
// ... and every field under these.
const std::vector<std::string> kNotInTheFirstSettleUnder = {"blade.", "metrics."};

bool ignored_by_first_settle(const std::string& path) {
  if (kNotInTheFirstSettle.count(path)) return true;
  for (const auto& prefix : kNotInTheFirstSettleUnder)
    if (path.rfind(prefix, 0) == 0) return true;
  return false;
}

json small_spec() {
  return json::parse(R"({
    "powder": {"particles": 300, "seed": 3},
    "bed": {"length": 0.5e-3, "reservoir_length": 0.5e-3, "width": 0.2e-3, "nominal_thickness": 100e-6,
            "overflow_length": 0.3e-3},
    "numerics": {"threads": 1}
  })");
}

struct Leaf {
  std::string path;  // dotted, as errors name it
  json node;         // the schema of the value
};

json load_schema() {
  std::ifstream in(RECOAT_SCHEMA_DIR "/recoating-spec.schema.json");
  return json::parse(in);
}

void collect(const json& schema, json node, const std::string& path, std::vector<Leaf>& out) {
  if (node.contains("$ref")) {
    const std::string ref = node["$ref"];
    node = schema["$defs"][ref.substr(ref.rfind('/') + 1)];
  }
  if (node.contains("properties")) {
    for (const auto& [k, v] : node["properties"].items()) collect(schema, v, path.empty() ? k : path + "." + k, out);
    return;
  }
  out.push_back({path, node});
}

json::json_pointer pointer(const std::string& dotted) {
  std::string p = "/" + dotted;
  for (char& c : p)
    if (c == '.') c = '/';
  return json::json_pointer(p);
}

// Values to try for a field: other enum members, the other boolean, numbers around its value
// (the spec's, else the schema default, else the particle law's for a wall law's field).
std::vector<json> candidates(const Leaf& leaf, const json& spec, const std::vector<Leaf>& all) {
  const json& n = leaf.node;
  if (n.contains("const")) return {n["const"]};
  if (n.contains("enum")) return std::vector<json>(n["enum"].begin(), n["enum"].end());
  const json type = n.value("type", json());
  auto is = [&](const char* t) { return type == t || (type.is_array() && std::find(type.begin(), type.end(), t) != type.end()); };
  if (is("boolean")) return {true, false};
  if (is("string")) return {"another text"};
  double v = 0;
  if (spec.contains(pointer(leaf.path)) && spec[pointer(leaf.path)].is_number()) {
    v = spec[pointer(leaf.path)];
  } else if (n.contains("default") && n["default"].is_number()) {
    v = n["default"];
  } else {
    const std::string field = leaf.path.substr(leaf.path.find('.') + 1);
    for (const auto& other : all)
      if (other.path == "contact." + field && other.node.contains("default") && other.node["default"].is_number())
        v = other.node["default"];
  }
  if (is("integer")) {
    const auto i = static_cast<long long>(v);
    return {i + 1, i + 2, i > 0 ? i - 1 : i + 3};
  }
  if (v == 0) return {1e-6, 1e-3, 0.1, 1.0, 2e-3, 1e-4};  // 1e-4: a window end inside the small bed
  return {v * 1.1, v * 0.9, v * 2, v / 2, 0.1 * v + 1e-6};
}

// Every field of a RecoatingSpec as text (complete: each schema field changes it, tested below).
std::string fingerprint(const RecoatingSpec& s) {
  std::ostringstream o;
  o.precision(17);
  auto law = [&](const ContactLaw& c) {
    o << c.normal.stiffness << ' ' << c.normal.restitution << ' ' << c.normal.tension_cutoff << ' '
      << c.tangential.friction << ' ' << c.tangential.stiffness_ratio << ' ' << int(c.tangential.slip_history) << ' '
      << int(c.rolling.law) << ' ' << c.rolling.viscous_coefficient << ' ' << c.rolling.friction << ' '
      << c.rolling.stiffness_ratio << ' ' << c.adhesion.surface_energy << ' ' << c.adhesion.hamaker << ' '
      << c.adhesion.cutoff_force_fraction << " | ";
  };
  const SizeDistribution& d = s.size_distribution;
  o << d.median_diameter << ' ' << d.sigma << ' ' << d.min_diameter << ' ' << d.max_diameter << ' ' << d.clamp << ' '
    << s.seed << ' ' << s.material.density << ' ' << s.particles << " | ";
  law(s.particle_particle);
  law(s.particle_substrate.value_or(s.particle_particle));
  law(s.particle_blade.value_or(s.particle_particle));
  for (double v : {s.bed_length, s.bed_width, s.nominal_thickness, s.blade_gap, s.reservoir_length, s.wall_thickness,
                   s.blade_thickness, s.blade_height, s.overflow_length, s.dose, s.dose_layers, s.piston_speed, s.blade_speed,
                   s.blade_travel_past_bed, s.settle_speed, s.max_settle_time, s.window_x0, s.window_x1,
                   s.metrics.ray_spacing, s.metrics.profile_cell, s.metrics.bin_size, s.metrics.sublayer_thickness,
                   s.metrics.empty_bin_threshold, s.snapshot_interval})
    o << v << ' ';
  const SimulationOptions& n = s.options;
  o << s.stage_snapshots << " | " << n.time_step << ' ' << n.allow_unsafe_time_step << ' ' << n.skin << ' ' << n.threads
    << ' ' << n.max_relative_overlap << ' ' << n.time_step_factor << ' ' << n.sleep.enabled << ' ' << n.sleep.speed << ' '
    << n.sleep.acceleration << ' ' << n.sleep.window << ' ' << n.sleep.check_interval << ' ' << n.sleep.wake_distance;
  return o.str();
}

struct Trial {
  std::string path;
  bool parsed = false;         // some candidate made a valid spec
  bool key_changed = false;    // some valid candidate changed the key
  bool spec_changed = false;   // ... changed the spec's fingerprint
  RecoatingSpec first_valid;   // the first valid changed spec
};

std::vector<Trial> change_every_field() {
  const json schema = load_schema();
  std::vector<Leaf> leaves;
  collect(schema, schema, "", leaves);
  const json base = small_spec();
  const std::string base_key = settling_key(parse_recoating_spec(base));
  const std::string base_print = fingerprint(parse_recoating_spec(base));
  std::vector<Trial> trials;
  for (const Leaf& leaf : leaves) {
    Trial t;
    t.path = leaf.path;
    for (const json& value : candidates(leaf, base, leaves)) {
      json changed = base;
      changed[pointer(leaf.path)] = value;
      try {
        const RecoatingSpec s = parse_recoating_spec(changed);
        if (!t.parsed) t.first_valid = s;
        t.parsed = true;
        t.key_changed = t.key_changed || settling_key(s) != base_key;
        t.spec_changed = t.spec_changed || fingerprint(s) != base_print;
      } catch (const InvalidScene&) {
      }
    }
    trials.push_back(std::move(t));
  }
  return trials;
}

TEST(SettledBedKey, ChangesForEveryFieldTheFirstSettleDependsOnAndNoOther) {
  const std::vector<Trial> trials = change_every_field();
  ASSERT_GT(trials.size(), 60u);  // the schema was read
  for (const Trial& t : trials) {
    ASSERT_TRUE(t.parsed) << t.path << ": no value tried made a valid spec; teach candidates() this field";
    if (ignored_by_first_settle(t.path))
      EXPECT_FALSE(t.key_changed) << t.path << " is listed as ignored by the first settle, but changes the key";
    else
      EXPECT_TRUE(t.key_changed) << t.path << " changes the first settle's spec but not settling_key(): add it "
                                              "there, or to kNotInTheFirstSettle if the settle truly ignores it";
  }
}

class MemoryStore : public SettledBedStore {
 public:
  std::optional<SettledBed> load(const std::string&) override { return std::nullopt; }
  void save(const std::string&, const SettledBed& b) override { bed = b; }
  std::optional<SettledBed> bed;
};

// The first settle alone (the run is cancelled as the dose starts).
SettledBed first_settle(RecoatingSpec s) {
  s.snapshot_interval = 0;  // a timed snapshot turns the store off
  MemoryStore store;
  try {
    run_recoating(s, [](const RecoatingStage& st) { return st.index == 0; }, &store);
  } catch (const Cancelled&) {
  }
  if (!store.bed) throw std::runtime_error("the first settle saved no bed");
  return *store.bed;
}

TEST(SettledBedKey, EveryFieldTheKeyLeavesOutLeavesTheSettledBedAsItIs) {
  const SettledBed base = first_settle(parse_recoating_spec(small_spec()));
  ASSERT_GT(base.steps, 0u);
  int checked = 0;
  for (const Trial& t : change_every_field()) {
    if (!ignored_by_first_settle(t.path) || !t.parsed) continue;
    const SettledBed bed = first_settle(t.first_valid);
    ++checked;
    EXPECT_EQ(bed.steps, base.steps) << t.path;
    ASSERT_EQ(bed.particles.size(), base.particles.size()) << t.path;
    EXPECT_EQ(bed.particles.position, base.particles.position) << t.path;
    EXPECT_EQ(bed.particles.velocity, base.particles.velocity) << t.path;
    EXPECT_EQ(bed.particles.angular_velocity, base.particles.angular_velocity) << t.path;
  }
  EXPECT_GT(checked, 20);
}

TEST(SpecDefaults, TheSchemaDefaultOfEveryFieldIsTheEnginesDefault) {
  // The fingerprint sees every field (else a default test below could pass unseen).
  for (const Trial& t : change_every_field())
    if (t.path != "kind" && t.path != "version" && t.path != "name" && t.path != "description") {
      EXPECT_TRUE(t.spec_changed) << t.path << " changes nothing fingerprint() shows: add the field there";
    }
  const json schema = load_schema();
  std::vector<Leaf> leaves;
  collect(schema, schema, "", leaves);
  const std::string defaults = fingerprint(parse_recoating_spec(json::object()));
  int compared = 0;
  for (const Leaf& leaf : leaves) {
    if (!leaf.node.contains("default") || leaf.node["default"].is_null()) continue;
    json spec = json::object();
    spec[pointer(leaf.path)] = leaf.node["default"];
    EXPECT_EQ(fingerprint(parse_recoating_spec(spec)), defaults)
        << leaf.path << ": the schema's default " << leaf.node["default"].dump() << " is not the engine's";
    ++compared;
  }
  EXPECT_GT(compared, 50);
}

std::set<std::string> schema_paths() {
  const json schema = load_schema();
  std::vector<Leaf> leaves;
  collect(schema, schema, "", leaves);
  std::set<std::string> paths;
  for (const Leaf& l : leaves)
    for (std::size_t dot = 0; dot != std::string::npos; dot = l.path.find('.', dot + 1))
      paths.insert(dot == 0 ? l.path : l.path.substr(0, dot));  // the leaf and every object above it
  return paths;
}

TEST(SpecPaths, EveryCrossFieldErrorNamesAFieldOfTheSchema) {
  const std::set<std::string> paths = schema_paths();
  ASSERT_TRUE(paths.count("powder.size_distribution.max_diameter"));
  ASSERT_TRUE(paths.count("powder.size_distribution"));
  std::vector<FieldError> seen;
  auto errors_of = [&](const char* text) {
    try {
      plan_recoating(parse_recoating_spec(json::parse(text)));
    } catch (const InvalidScene& e) {
      seen.insert(seen.end(), e.errors().begin(), e.errors().end());
      return e.errors().size();
    }
    return std::size_t{0};
  };
  EXPECT_EQ(errors_of(R"({"bed": {"nominal_thickness": 5e-6}, "blade": {"gap": 0}})"), 1u);  // nothing fits
  EXPECT_EQ(errors_of(R"({"powder": {"size_distribution": {"min_diameter": 40e-6, "max_diameter": 30e-6}}})"), 1u);
  // No grid row fits in the width (with metrics cells that tile it, else those are named first).
  EXPECT_EQ(errors_of(R"({"bed": {"width": 30e-6}, "metrics": {"profile_cell": 10e-6, "bin_size": 10e-6}})"), 1u);
  EXPECT_EQ(errors_of(R"({"metrics": {"bin_size": 0.3e-3}})"), 1u);  // 1 mm wide: no whole number of bins
  // Every check of the engine's recoating validation at once.
  RecoatingSpec bad;
  for (double* v : {&bad.bed_length, &bad.bed_width, &bad.nominal_thickness, &bad.reservoir_length, &bad.wall_thickness,
                    &bad.blade_thickness, &bad.blade_height, &bad.overflow_length, &bad.piston_speed, &bad.blade_speed,
                    &bad.settle_speed, &bad.max_settle_time, &bad.blade_gap, &bad.dose, &bad.blade_travel_past_bed,
                    &bad.material.density, &bad.size_distribution.median_diameter, &bad.size_distribution.sigma,
                    &bad.size_distribution.min_diameter})
    *v = -1;
  bad.size_distribution.max_diameter = -2;
  bad.particles = 0;
  const std::vector<FieldError> all = validate(bad);
  EXPECT_EQ(all.size(), 21u);
  seen.insert(seen.end(), all.begin(), all.end());
  for (const FieldError& e : seen) EXPECT_TRUE(paths.count(e.field)) << "\"" << e.field << "\" is not a field of the spec";
}

}  // namespace
}  // namespace recoat
