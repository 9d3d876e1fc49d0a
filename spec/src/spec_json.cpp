#include "recoat/spec_json.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <set>
#include <sstream>

namespace recoat {
namespace {

using nlohmann::json;
constexpr double kInf = std::numeric_limits<double>::infinity();

std::string show(const json& v) {
  std::string s = v.dump();
  return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}
std::string num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// "[lo, hi] unit", with "(" / ")" for open ends.
std::string range_text(double lo, double hi, bool lo_open, bool hi_open, const char* unit) {
  std::string range = (lo_open ? "(" : "[") + num(lo) + ", " + (hi == kInf ? "inf" : num(hi)) + (hi_open ? ")" : "]");
  if (*unit) range += std::string(" ") + unit;
  return range;
}

// Reads one JSON object, remembering which keys were used so that unknown ones (typos) are
// reported, and checking each value's type and range against the field's declaration.
class Reader {
 public:
  Reader(const json* j, std::string path, std::vector<FieldError>& errors)
      : j_(j), path_(std::move(path)), errors_(errors) {
    if (j_ && !j_->is_object()) {
      errors_.push_back({path_.empty() ? "(document)" : path_, show(*j_), "an object"});
      j_ = nullptr;
    }
  }
  // The JSON path of a key here; an empty key (which JSON allows) is written "" so that a
  // field error never names nothing (found by tests/fuzz/fuzz_spec.cpp).
  std::string at(const char* key) const {
    const std::string k = *key ? key : "\"\"";
    return path_.empty() ? k : path_ + "." + k;
  }

  // A number in [lo, hi] (open ends when lo_open/hi_open); missing or null gives def.
  double number(const char* key, double def, double lo, double hi, bool lo_open = false, bool hi_open = false,
                const char* unit = "") {
    const json* v = get(key);
    if (!v || v->is_null()) return def;
    if (!v->is_number()) return bad(key, *v, "a number"), def;
    const double x = v->get<double>();
    const bool ok = std::isfinite(x) && (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
    if (!ok) {
      bad(key, *v, range_text(lo, hi, lo_open, hi_open, unit));
    }
    return x;
  }
  // A number the schema lists as required: missing or null is an error naming the field.
  double required_number(const char* key, double lo, double hi, bool lo_open, bool hi_open, const char* unit) {
    const json* v = get(key);
    if (v && !v->is_null()) return number(key, 0.0, lo, hi, lo_open, hi_open, unit);
    errors_.push_back({at(key), "(missing)", "required: a number in " + range_text(lo, hi, lo_open, hi_open, unit)});
    return 0.0;
  }
  std::optional<double> optional_number(const char* key, double lo, double hi, bool lo_open, const char* unit) {
    const json* v = get(key);
    if (!v || v->is_null()) return std::nullopt;
    return number(key, 0.0, lo, hi, lo_open, false, unit);
  }
  // A string of at most max_length bytes without control characters (names end up in logs,
  // file headers and terminals); missing or null is fine.
  void text(const char* key, std::size_t max_length) {
    const json* v = get(key);
    if (!v || v->is_null()) return;
    if (!v->is_string()) return bad(key, *v, "a string");
    const auto& t = v->get_ref<const std::string&>();
    const bool control = std::any_of(t.begin(), t.end(), [](char c) { return (c >= 0 && c < 0x20) || c == 0x7f; });
    if (t.size() > max_length || control)
      bad(key, *v, "a string of at most " + std::to_string(max_length) + " bytes, no control characters");
  }
  bool boolean(const char* key, bool def) {
    const json* v = get(key);
    if (!v || v->is_null()) return def;
    if (!v->is_boolean()) return bad(key, *v, "true or false"), def;
    return v->get<bool>();
  }
  std::uint64_t integer(const char* key, std::uint64_t def, std::uint64_t lo, std::uint64_t hi) {
    const json* v = get(key);
    if (!v || v->is_null()) return def;
    if (!v->is_number_integer() || (v->is_number_integer() && v->get<std::int64_t>() < 0) ||
        v->get<std::uint64_t>() < lo || v->get<std::uint64_t>() > hi)
      return bad(key, *v, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]"), def;
    return v->get<std::uint64_t>();
  }
  std::string choice(const char* key, const std::string& def, const std::vector<std::string>& allowed) {
    const json* v = get(key);
    if (!v || v->is_null()) return def;
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + ("\"" + a + "\"");
    if (!v->is_string()) return bad(key, *v, "one of " + list), def;
    const auto s = v->get<std::string>();
    for (const auto& a : allowed)
      if (s == a) return s;
    bad(key, *v, "one of " + list);
    return def;
  }
  Reader object(const char* key) { return Reader(get(key), at(key), errors_); }
  Vec3 vec3(const char* key, const Vec3& def) {
    const json* v = get(key);
    if (!v || v->is_null()) return def;
    if (!v->is_array() || v->size() != 3 || !(*v)[0].is_number() || !(*v)[1].is_number() || !(*v)[2].is_number())
      return bad(key, *v, "[x, y, z], three numbers"), def;
    return Vec3((*v)[0].get<double>(), (*v)[1].get<double>(), (*v)[2].get<double>());
  }
  // Elements of an array of objects, each read with its own path "key[i]".
  std::vector<Reader> objects(const char* key) {
    std::vector<Reader> out;
    const json* v = get(key);
    if (!v || v->is_null()) return out;
    if (!v->is_array()) return bad(key, *v, "an array"), out;
    for (std::size_t i = 0; i < v->size(); ++i) out.emplace_back(&(*v)[i], at(key) + "[" + std::to_string(i) + "]", errors_);
    return out;
  }
  bool present(const char* key) const { return j_ && j_->contains(key) && !(*j_)[key].is_null(); }

  // Unknown keys are errors: a misspelt field must not silently fall back to its default.
  void finish() {
    if (!j_) return;
    for (auto it = j_->begin(); it != j_->end(); ++it)
      if (!used_.count(it.key())) {
        std::string known;
        for (const auto& k : used_) known += (known.empty() ? "" : ", ") + k;
        errors_.push_back({at(it.key().c_str()), show(it.value()), "an unknown field (known here: " + known + ")"});
      }
  }
  // Declares keys read elsewhere so finish() does not flag them.
  void declare(const char* key) { used_.insert(key); }

 private:
  const json* get(const char* key) {
    used_.insert(key);
    if (!j_ || !j_->contains(key)) return nullptr;
    return &(*j_)[key];
  }
  void bad(const char* key, const json& v, const std::string& allowed) { errors_.push_back({at(key), show(v), allowed}); }

  const json* j_;
  std::string path_;
  std::vector<FieldError>& errors_;
  std::set<std::string> used_;
};

// One interaction class. `base` supplies the defaults (the particle-particle values for walls).
ContactLaw read_law(Reader& r, const ContactLaw& base, bool stiffness_from_gamma) {
  ContactLaw law = base;
  law.adhesion.surface_energy = r.number("surface_energy", base.adhesion.surface_energy, 0, 1, false, false, "J/m^2");
  law.adhesion.hamaker = r.number("hamaker", base.adhesion.hamaker, 0, 1e-15, true, false, "J");
  law.adhesion.cutoff_force_fraction =
      r.number("cutoff_force_fraction", base.adhesion.cutoff_force_fraction, 0, 1, true, true);
  const auto k = r.optional_number("stiffness", 0, 1e9, true, "N/m");
  law.normal.stiffness = k ? *k : (stiffness_from_gamma ? paper_stiffness(law.adhesion.surface_energy) : base.normal.stiffness);
  law.normal.restitution = r.number("restitution", base.normal.restitution, 0, 1);
  law.normal.tension_cutoff = r.boolean("tension_cutoff", base.normal.tension_cutoff);
  law.tangential.friction = r.number("friction", base.tangential.friction, 0, 10);
  law.tangential.stiffness_ratio = r.number("tangential_stiffness_ratio", base.tangential.stiffness_ratio, 0, 10, true);
  const std::string slip = r.choice("slip_history",
                                    base.tangential.slip_history == SlipHistory::always_increment ? "always_increment"
                                                                                                  : "skip_after_slip",
                                    {"skip_after_slip", "always_increment"});
  law.tangential.slip_history = slip == "always_increment" ? SlipHistory::always_increment : SlipHistory::skip_after_slip;
  Reader roll = r.object("rolling");
  const std::string kind = roll.choice("law",
                                       base.rolling.law == RollingLaw::viscous  ? "viscous"
                                       : base.rolling.law == RollingLaw::spring ? "spring"
                                                                                : "none",
                                       {"none", "viscous", "spring"});
  law.rolling.law = kind == "viscous" ? RollingLaw::viscous : kind == "spring" ? RollingLaw::spring : RollingLaw::none;
  law.rolling.viscous_coefficient = roll.number("viscous_coefficient", base.rolling.viscous_coefficient, 0, 1, false, false, "s");
  law.rolling.friction = roll.number("friction", base.rolling.friction, 0, 10);
  law.rolling.stiffness_ratio = roll.number("stiffness_ratio", base.rolling.stiffness_ratio, 0, 10, true);
  roll.finish();
  return law;
}

void read_powder(Reader& powder, SizeDistribution& psd_out, std::uint64_t& seed, std::size_t& particles, Material& material) {
  material.density = powder.number("density", material.density, 0, 1e5, true, false, "kg/m^3");
  particles = powder.integer("particles", particles, 1, 5'000'000);
  seed = powder.integer("seed", seed, 0, std::numeric_limits<std::uint64_t>::max());
  Reader psd = powder.object("size_distribution");
  psd_out.median_diameter = psd.number("median_diameter", psd_out.median_diameter, 0, 1e-2, true, false, "m");
  psd_out.sigma = psd.number("sigma", psd_out.sigma, 0, 3);
  psd_out.min_diameter = psd.number("min_diameter", psd_out.min_diameter, 0, 1e-2, true, false, "m");
  psd_out.max_diameter = psd.number("max_diameter", psd_out.max_diameter, 0, 1e-2, true, false, "m");
  psd_out.clamp = psd.choice("truncation", psd_out.clamp ? "clamp" : "reject", {"reject", "clamp"}) == "clamp";
  psd.finish();
  powder.finish();
}

// "kind", "version", "name", "description": the header every kind shares.
void read_header(Reader& root, const char* kind) {
  root.choice("kind", kind, {kind});
  root.integer("version", 1, 1, 1);
  root.text("name", 200);
  root.text("description", 10000);
}

// "contact" (k_N follows its surface energy unless given) and "substrate" (copies "contact").
void read_particle_and_substrate_laws(Reader& root, ContactLaw& particle, std::optional<ContactLaw>& substrate) {
  Reader contact = root.object("contact");
  particle = read_law(contact, paper_reference_law(), true);
  contact.finish();
  Reader sub = root.object("substrate");
  substrate = read_law(sub, particle, false);
  sub.finish();
}

void read_numerics(Reader& numerics, SimulationOptions& o) {
  o.time_step = numerics.number("time_step", o.time_step, 0, 1, false, false, "s (0: 0.2*sqrt(m_min/k_N))");
  o.allow_unsafe_time_step = numerics.boolean("allow_unsafe_time_step", o.allow_unsafe_time_step);
  o.skin = numerics.number("skin", o.skin, 0, 1e-3, false, false, "m (0: half the smallest radius)");
  o.threads = static_cast<int>(numerics.integer("threads", o.threads, 0, 256));
  o.max_relative_overlap = numerics.number("max_relative_overlap", o.max_relative_overlap, 0, 10, true);
  o.time_step_factor = numerics.number("time_step_factor", o.time_step_factor, 0, 2, true, false,
                                       "(time step / sqrt(m_min/k_N); above 0.2 only with allow_unsafe_time_step)");
  Reader sleep = numerics.object("sleep");
  SleepOptions& z = o.sleep;
  z.enabled = sleep.boolean("enabled", z.enabled);
  z.speed = sleep.number("speed", z.speed, 0, 10, true, false, "m/s");
  z.acceleration = sleep.number("acceleration", z.acceleration, 0, 1e4, true, false, "m/s^2");
  z.window = sleep.number("window", z.window, 0, 10, true, false, "s");
  z.check_interval = static_cast<std::uint64_t>(sleep.integer("check_interval", static_cast<long long>(z.check_interval), 1, 100000));
  z.wake_distance = sleep.number("wake_distance", z.wake_distance, 0, 0.1, false, false, "m (0: largest diameter + skin)");
  sleep.finish();
  numerics.finish();
}

}  // namespace

PackingSpec parse_packing_spec(const json& j) {
  std::vector<FieldError> errors;
  PackingSpec s;
  Reader root(&j, "", errors);
  read_header(root, "packing");
  Reader powder = root.object("powder");
  read_powder(powder, s.size_distribution, s.seed, s.particles, s.material);
  read_particle_and_substrate_laws(root, s.particle_particle, s.particle_substrate);
  Reader box = root.object("box");
  s.box_length = box.number("length", s.box_length, 0, 0.1, true, false, "m (periodic x)");
  s.box_width = box.number("width", s.box_width, 0, 0.1, true, false, "m (periodic y)");
  box.finish();
  Reader proc = root.object("process");
  s.settle_speed = proc.number("settle_speed", s.settle_speed, 0, 10, true, false, "m/s");
  s.max_settle_time = proc.number("max_settle_time", s.max_settle_time, 0, 100, true, false, "s");
  proc.finish();
  Reader met = root.object("metrics");
  s.bin_height = met.number("bin_height", s.bin_height, 0, 1e-2, true, false, "m");
  met.finish();
  Reader numerics = root.object("numerics");
  read_numerics(numerics, s.options);
  root.finish();
  if (errors.empty()) errors = validate(s);
  if (!errors.empty()) throw InvalidScene(std::move(errors));
  return s;
}

nlohmann::json packing_json(const PackingResult& r, const RunInfo& run) {
  json profile = json::array();
  for (const auto& b : r.profile) profile.push_back({{"z_min", b.z_min}, {"z_max", b.z_max}, {"packing_fraction", b.packing_fraction}});
  return {{"bulk_packing_fraction", r.bulk_packing_fraction},
          {"bed_height", r.bed_height},
          {"coordination_number", r.coordination_number},
          {"profile", profile},
          {"particles", {{"total", r.particles.size()}}},
          {"warnings", r.warnings},
          {"run", {{"steps", r.steps}, {"time_step", r.time_step}, {"simulated_time", r.simulated_time},
                   {"wall_time", run.wall_time}, {"threads", r.threads}, {"version", RECOAT_VERSION}}},
          {"units", "SI (m, s); packing fractions dimensionless"}};
}

std::string spec_kind(const json& j) {
  if (!j.is_object()) throw InvalidScene({{"(document)", show(j), "an object"}});
  if (!j.contains("kind")) return "recoating";
  const json& k = j["kind"];
  if (k.is_string() && (k == "recoating" || k == "custom" || k == "packing")) return k.get<std::string>();
  throw InvalidScene({{"kind", show(k), "one of \"recoating\", \"packing\", \"custom\""}});
}

CustomSpec parse_custom_spec(const json& j) {
  std::vector<FieldError> errors;
  CustomSpec c;
  Reader root(&j, "", errors);
  read_header(root, "custom");
  Scene& s = c.scene;
  Reader dom = root.object("domain");
  s.domain.lo = dom.vec3("lo", Vec3::Zero());
  s.domain.hi = dom.vec3("hi", Vec3::Constant(1e-3));
  {
    Reader per = dom.object("periodic");
    s.domain.periodic[0] = per.boolean("x", false);
    s.domain.periodic[1] = per.boolean("y", false);
    s.domain.periodic[2] = per.boolean("z", false);
    per.finish();
  }
  dom.finish();
  s.gravity = root.vec3("gravity", Vec3(0, 0, -9.81));
  s.materials.clear();
  for (Reader& m : root.objects("materials")) {
    Material mat;
    mat.density = m.number("density", 4430, 0, 1e5, true, false, "kg/m^3");
    m.declare("name");
    m.finish();
    s.materials.push_back(mat);
  }
  if (s.materials.empty()) s.materials.push_back(Material{});
  s.interactions.clear();
  for (Reader& l : root.objects("interactions")) {
    s.interactions.push_back(read_law(l, paper_reference_law(), true));
    l.declare("name");
    l.finish();
  }
  if (s.interactions.empty()) s.interactions.push_back(paper_reference_law());
  for (Reader& p : root.objects("particles")) {
    Particle q;
    q.id = p.integer("id", s.particles.size(), 0, std::numeric_limits<std::uint64_t>::max());
    q.position = p.vec3("position", Vec3::Zero());
    q.velocity = p.vec3("velocity", Vec3::Zero());
    q.angular_velocity = p.vec3("angular_velocity", Vec3::Zero());
    q.radius = p.required_number("radius", 0, 1, true, false, "m");
    q.material = static_cast<int>(p.integer("material", 0, 0, 1000));
    q.fixed = p.boolean("fixed", false);
    p.finish();
    s.particles.push_back(q);
  }
  for (Reader& w : root.objects("walls")) {
    Wall wall;
    wall.name = "wall";
    w.declare("name");
    if (w.present("plane")) {
      Reader pl = w.object("plane");
      wall.shape = Plane{pl.vec3("point", Vec3::Zero()), pl.vec3("normal", Vec3::UnitZ())};
      pl.finish();
    } else {
      Reader b = w.object("box");
      wall.shape = Box{b.vec3("lo", Vec3::Zero()), b.vec3("hi", Vec3::Zero())};
      b.finish();
    }
    wall.velocity = w.vec3("velocity", Vec3::Zero());
    wall.interaction = static_cast<int>(w.integer("interaction", 0, 0, 1000));
    w.finish();
    s.walls.push_back(wall);
  }
  c.duration = root.required_number("duration", 0, 1e3, true, false, "s");
  Reader out = root.object("output");
  c.snapshot_interval = out.number("interval", 0.0, 0, 1e3, false, false, "s (0: start and end only)");
  out.finish();
  Reader numerics = root.object("numerics");
  read_numerics(numerics, c.options);
  root.finish();
  if (errors.empty()) errors = validate(c.scene, c.options);  // the engine's checks, same paths
  if (!errors.empty()) throw InvalidScene(std::move(errors));
  return c;
}

RecoatingSpec parse_recoating_spec(const json& j) {
  std::vector<FieldError> errors;
  RecoatingSpec s;
  Reader root(&j, "", errors);
  read_header(root, "recoating");

  Reader powder = root.object("powder");
  read_powder(powder, s.size_distribution, s.seed, s.particles, s.material);

  // k_N follows the particle surface energy unless given (docs/model.md section 3); walls share it.
  read_particle_and_substrate_laws(root, s.particle_particle, s.particle_substrate);
  Reader blade = root.object("blade");
  s.blade_speed = blade.number("speed", s.blade_speed, 0, 10, true, false, "m/s");
  s.blade_gap = blade.number("gap", s.blade_gap, 0, 1e-2, false, false, "m");
  s.blade_thickness = blade.number("thickness", s.blade_thickness, 0, 1e-1, true, false, "m");
  s.blade_height = blade.number("height", s.blade_height, 0, 1e-1, true, false, "m");
  s.particle_blade = read_law(blade, s.particle_particle, false);  // the law's keys sit beside speed etc.
  blade.finish();

  Reader bed = root.object("bed");
  s.bed_length = bed.number("length", s.bed_length, 0, 0.1, true, false, "m");
  s.bed_width = bed.number("width", s.bed_width, 0, 0.1, true, false, "m");
  s.nominal_thickness = bed.number("nominal_thickness", s.nominal_thickness, 0, 1e-2, true, false, "m");
  s.reservoir_length = bed.number("reservoir_length", s.reservoir_length, 0, 0.1, true, false, "m");
  s.wall_thickness = bed.number("wall_thickness", s.wall_thickness, 0, 1e-2, true, false, "m");
  s.overflow_length = bed.number("overflow_length", s.overflow_length, 0, 0.1, true, false, "m");
  bed.finish();

  Reader proc = root.object("process");
  s.dose = proc.number("dose", s.dose, 0, 0.1, false, false, "m (0: automatic)");
  s.dose_layers = proc.number("dose_layers", s.dose_layers, 0, 20, true, false, "layer volumes");
  if (s.dose > 0 && proc.present("dose_layers"))  // one of the two sets the dose, never both
    errors.push_back({"process.dose_layers", json(s.dose_layers).dump(), "only with process.dose 0 (automatic)"});
  s.piston_speed = proc.number("piston_speed", s.piston_speed, 0, 10, true, false, "m/s");
  s.blade_travel_past_bed = proc.number("blade_travel_past_bed", s.blade_travel_past_bed, 0, 0.1, false, false, "m");
  s.settle_speed = proc.number("settle_speed", s.settle_speed, 0, 10, true, false, "m/s");
  s.max_settle_time = proc.number("max_settle_time", s.max_settle_time, 0, 100, true, false, "s");
  proc.finish();

  Reader met = root.object("metrics");
  Reader win = met.object("window");
  s.window_x0 = win.number("x0", s.window_x0, 0, 0.1, false, false, "m from the bed's left edge");
  s.window_x1 = win.number("x1", s.window_x1, 0, 0.1, false, false, "m from the bed's left edge (x1 <= x0: central 60 %)");
  win.finish();
  s.metrics.ray_spacing = met.number("ray_spacing", s.metrics.ray_spacing, 0, 1e-3, true, false, "m");
  s.metrics.profile_cell = met.number("profile_cell", s.metrics.profile_cell, 0, 1e-2, true, false, "m");
  s.metrics.bin_size = met.number("bin_size", s.metrics.bin_size, 0, 1e-2, true, false, "m");
  s.metrics.sublayer_thickness = met.number("sublayer_thickness", s.metrics.sublayer_thickness, 0, 1e-2, true, false, "m");
  s.metrics.empty_bin_threshold = met.number("empty_bin_threshold", s.metrics.empty_bin_threshold, 0, 1);
  met.finish();

  Reader output = root.object("output");
  s.stage_snapshots = output.boolean("stage_snapshots", s.stage_snapshots);
  s.snapshot_interval = output.number("snapshot_interval", s.snapshot_interval, 0, 100, false, false, "s of simulated time (0: none)");
  output.finish();
  Reader numerics = root.object("numerics");
  read_numerics(numerics, s.options);
  root.finish();

  if (errors.empty()) errors = validate(s);  // cross-field checks of the engine
  if (!errors.empty()) throw InvalidScene(std::move(errors));
  return s;
}

RecoatingSpec parse_recoating_spec_text(const std::string& text) {
  return parse_recoating_spec(parse_json_document(text));
}

nlohmann::json layer_metrics_json(const LayerMetrics& m) {
  json sub = json::array();
  for (const auto& l : m.sublayers) sub.push_back({{"z_min", l.z_min}, {"z_max", l.z_max}, {"packing_fraction", l.packing_fraction}});
  return {
      {"packing_fraction", {{"mean", m.packing_fraction.mean()}, {"std", m.packing_fraction.stddev()}}},
      {"packing_fraction_nominal",
       {{"mean", m.packing_fraction_nominal.mean()}, {"std", m.packing_fraction_nominal.stddev()}}},
      {"layer_height",
       {{"mean", m.layer_height},
        {"std", m.layer_height_std},
        {"mean_over_nominal", m.nominal_thickness > 0 ? m.layer_height / m.nominal_thickness : 0.0}}},
      {"nominal_thickness", m.nominal_thickness},
      {"sublayers", sub},
      {"empty_bin_fraction", m.empty_bin_fraction},
      {"bare_substrate_fraction", m.bare_substrate_fraction},
      {"resolution", {{"ray_spacing", m.ray_spacing}, {"profile_cell", m.profile_cell}, {"bin_size", m.bin_size}}},
  };
}

nlohmann::json metrics_json(const RecoatingResult& r, const RunInfo& run) {
  json j = layer_metrics_json(r.metrics);
  j["reservoir_packing_fraction"] = r.reservoir_packing_fraction;
  j["particles"] = {{"total", r.particles_total},
                    {"in_layer", r.particles_in_layer},
                    {"overflow", r.particles_overflow},
                    {"lost", r.particles_lost}};
  // Where the lost ones went (the first kLostListed): a user seeing "2 lost" can look.
  constexpr std::size_t kLostListed = 100;
  json lost = json::array();
  for (std::size_t k = 0; k < r.lost_particles.size() && k < kLostListed; ++k) {
    const RemovedParticle& q = r.lost_particles[k];
    lost.push_back({{"id", q.id},
                    {"time", q.time},
                    {"position", {q.position.x(), q.position.y(), q.position.z()}},
                    {"velocity", {q.velocity.x(), q.velocity.y(), q.velocity.z()}}});
  }
  j["particles"]["lost_particles"] = lost;
  j["run"] = {{"steps", r.steps},
              {"time_step", r.time_step},
              {"simulated_time", r.simulated_time},
              {"wall_time", run.wall_time},
              {"threads", run.threads},
              {"peak_relative_overlap", r.peak_overlap},
              {"settled_bed_reused", r.settled_bed_reused},
              {"version", RECOAT_VERSION}};
  json stages = json::array();
  for (const StageTiming& t : r.stage_timings)
    stages.push_back({{"stage", t.stage},
                      {"steps", t.steps},
                      {"wall_time", t.wall_time},
                      {"integrate", t.phases.integrate},
                      {"neighbor_build", t.phases.neighbor_build},
                      {"forces", t.phases.forces},
                      {"checks", t.phases.checks},
                      {"neighbor_rebuilds", t.neighbor_rebuilds}});
  j["run"]["stages"] = stages;
  // Where the process stages' largest overlap was: a squeeze under the blade reads differently from two particles.
  const ProcessOverlapPeak& pk = r.process_overlap_peak;
  json peak = {{"relative", pk.relative},
               {"stage", pk.stage},
               {"time", pk.time},
               {"particle_id", pk.particle_id},
               {"position", {pk.position.x(), pk.position.y(), pk.position.z()}}};
  if (pk.partner_id >= 0) peak["partner_id"] = pk.partner_id;
  else peak["wall"] = pk.wall;
  j["run"]["process_overlap_peak"] = peak;
  if (r.resumed_at_step > 0) {  // only then: a run from the start has the document it always had
    j["run"]["resumed_at_step"] = r.resumed_at_step;
    j["run"]["wall_time_before_resume"] = r.wall_time_before_resume;
  }
  j["warnings"] = r.warnings;
  j["units"] = "SI (m, s, kg); packing fractions dimensionless";
  return j;
}

nlohmann::json custom_json(const CustomResult& r, const RunInfo& run) {
  json frames = json::array();
  for (const auto& f : r.frames) {
    const Diagnostics& d = f.diagnostics;
    json walls = json::array();
    for (const auto& w : f.wall_force) walls.push_back({w.x(), w.y(), w.z()});
    frames.push_back({{"time", f.time},
                      {"step", d.step},
                      {"particles", d.particles},
                      {"kinetic_translational", d.kinetic_translational},
                      {"kinetic_rotational", d.kinetic_rotational},
                      {"potential_elastic", d.potential_elastic},
                      {"potential_adhesive", d.potential_adhesive},
                      {"potential_gravity", d.potential_gravity},
                      {"wall_work", d.wall_work},
                      {"dissipated_work", d.dissipated_work},
                      {"max_relative_overlap", d.max_relative_overlap},
                      {"coordination_number", d.coordination_number},
                      {"at_rest", d.at_rest},
                      {"wall_force", walls}});
  }
  return {{"frames", frames},
          {"removed", r.removed.size()},
          {"run", {{"steps", r.steps}, {"time_step", r.time_step}, {"wall_time", run.wall_time},
                   {"threads", r.threads}, {"version", RECOAT_VERSION}}},
          {"units", "SI (m, s, kg, J, N)"}};
}

nlohmann::json errors_json(const std::vector<FieldError>& errors) {
  json list = json::array();
  for (const auto& e : errors) list.push_back({{"field", e.field}, {"value", e.value}, {"allowed", e.allowed}});
  return list;
}

}  // namespace recoat
