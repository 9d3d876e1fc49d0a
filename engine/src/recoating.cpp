// The recoating process (seed paper section 3): scene construction and the stage runner. It uses
// only the public engine API.
#include "recoat/recoating.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace recoat {
namespace {

// Wall indices in recoating_scene().
enum WallIndex : std::size_t { kPiston, kReservoirWall, kSeparator, kBedFloor, kBedRightWall, kBlade };

struct Layout {
  double w, xr0, xr1;   // wall thickness; reservoir x range [xr0, xr1] (xr1 = -w)
  double piston_top;    // initial piston top z
  double grid_top;      // top of the initial particle grid
  double x_min, x_max, z_min, z_max;
};

Layout layout(const RecoatingSpec& s, double particle_volume) {
  Layout l;
  l.w = s.wall_thickness;
  l.xr1 = -l.w;
  l.xr0 = l.xr1 - s.reservoir_length;
  // Settled powder height at a packing of about 0.55; start the piston so that its top sits a
  // fifth of that below the bed edges: the blade sees no powder before the dose.
  const double settled = particle_volume / (0.55 * s.reservoir_length * s.bed_width);
  l.piston_top = -1.2 * settled - s.size_distribution.max_diameter;
  const double pitch = s.size_distribution.max_diameter * 1.05;
  const double per_layer = std::floor(s.reservoir_length / pitch) * std::floor(s.bed_width / pitch);
  l.grid_top = l.piston_top + pitch * (std::ceil(s.particles / std::max(1.0, per_layer)) + 1);
  l.x_min = l.xr0 - s.blade_thickness - l.w;
  l.x_max = s.bed_length + l.w + s.overflow_length;
  l.z_min = std::min(l.piston_top, -s.nominal_thickness) - 4 * l.w;
  l.z_max = std::max(l.grid_top, s.blade_gap + s.blade_height) + 1e-4;
  return l;
}

// A settle runs in chunks of this many steps until the rms speed is low or
// floor(max_settle_time / dt) steps are done or passed.
constexpr std::uint64_t kSettleChunk = 500;

// The blade's path: from its parked place left of the reservoir to past the right bed wall.
double blade_travel(const RecoatingSpec& s, const Layout& l) {
  return (s.bed_length + l.w + s.blade_travel_past_bed) - (l.xr0 - s.blade_thickness);
}

double particle_volume(const std::vector<Particle>& particles) {
  double v = 0;
  for (const auto& p : particles) v += 4.0 / 3.0 * std::numbers::pi * std::pow(p.radius, 3);
  return v;
}

void require_all_placed(const Scene& scene, const RecoatingSpec& s) {
  if (scene.particles.size() < s.particles)
    throw InvalidScene({{"particles", std::to_string(s.particles),
                         "<= " + std::to_string(scene.particles.size()) + " (the reservoir grid is full)"}});
}

Box y_box(double x0, double x1, double z0, double z1, double width) {
  return Box{Vec3(x0, -width, z0), Vec3(x1, 2 * width, z1)};  // spans the periodic y range
}

// Root-mean-square speed sqrt(2 KE / M), rotation included: the settling criterion.
double rms_speed(const Simulation& sim, double density) {
  const Diagnostics d = sim.diagnostics();
  double mass = 0;
  for (double r : sim.snapshot().radius) mass += 4.0 / 3.0 * std::numbers::pi * r * r * r * density;
  return mass > 0 ? std::sqrt(2 * (d.kinetic_translational + d.kinetic_rotational) / mass) : 0.0;
}

}  // namespace

double paper_stiffness(double gamma) { return 0.05 * std::max(1.0, gamma / 1e-4); }

ContactLaw paper_reference_law() {
  ContactLaw law;
  law.normal = {0.05, 0.4, true};
  law.tangential.friction = 0.4;
  law.adhesion = {1e-4, 40e-20, 0.01};
  return law;
}

std::vector<FieldError> validate(const RecoatingSpec& s) {
  std::vector<FieldError> e;
  auto text = [](double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  };
  auto positive = [&](const char* f, double v) {
    if (!(v > 0 && std::isfinite(v))) e.push_back({f, text(v), "> 0 and finite"});
  };
  positive("bed_length", s.bed_length);
  positive("bed_width", s.bed_width);
  positive("nominal_thickness", s.nominal_thickness);
  positive("reservoir_length", s.reservoir_length);
  positive("wall_thickness", s.wall_thickness);
  positive("blade_thickness", s.blade_thickness);
  positive("blade_height", s.blade_height);
  positive("overflow_length", s.overflow_length);
  positive("piston_speed", s.piston_speed);
  positive("blade_speed", s.blade_speed);
  positive("settle_speed", s.settle_speed);
  positive("max_settle_time", s.max_settle_time);
  if (!(s.blade_gap >= 0 && std::isfinite(s.blade_gap))) e.push_back({"blade_gap", text(s.blade_gap), ">= 0 and finite"});
  if (!(s.dose >= 0 && std::isfinite(s.dose))) e.push_back({"dose", text(s.dose), ">= 0 (0: automatic)"});
  if (!(s.blade_travel_past_bed >= 0)) e.push_back({"blade_travel_past_bed", text(s.blade_travel_past_bed), ">= 0"});
  if (s.particles < 1) e.push_back({"particles", "0", ">= 1"});
  if (!(s.material.density > 0)) e.push_back({"material.density", text(s.material.density), "> 0"});
  if (!(s.size_distribution.median_diameter > 0 && s.size_distribution.min_diameter > 0 &&
        s.size_distribution.max_diameter >= s.size_distribution.min_diameter && s.size_distribution.sigma >= 0))
    e.push_back({"size_distribution", "median " + text(s.size_distribution.median_diameter) + ", [" +
                                          text(s.size_distribution.min_diameter) + ", " +
                                          text(s.size_distribution.max_diameter) + "]",
                 "median > 0, sigma >= 0, 0 < min_diameter <= max_diameter"});
  if (e.empty() && s.nominal_thickness + s.blade_gap < s.size_distribution.min_diameter)
    e.push_back({"nominal_thickness", text(s.nominal_thickness),
                 ">= min_diameter - blade_gap: otherwise no particle fits under the blade"});
  return e;
}

Scene recoating_scene(const RecoatingSpec& s) {
  if (auto errors = validate(s); !errors.empty()) throw InvalidScene(std::move(errors));
  const auto radii = sample_radii(s.size_distribution, s.particles, s.seed);
  double volume = 0;
  for (double r : radii) volume += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  const Layout l = layout(s, volume);

  Scene scene;
  scene.domain.lo = Vec3(l.x_min, 0, l.z_min);
  scene.domain.hi = Vec3(l.x_max, s.bed_width, l.z_max);
  scene.domain.periodic[0] = false;
  scene.domain.periodic[1] = true;
  scene.domain.periodic[2] = false;
  scene.materials = {s.material};
  scene.interactions = {s.particle_particle, s.particle_substrate.value_or(s.particle_particle),
                        s.particle_blade.value_or(s.particle_particle)};
  const double W = s.bed_width, t0 = s.nominal_thickness, L = s.bed_length;
  scene.walls = {
      {"reservoir_piston", y_box(l.xr0, l.xr1, l.piston_top - l.w, l.piston_top, W), Vec3::Zero(), 1},
      {"reservoir_wall", y_box(l.xr0 - s.blade_thickness, l.xr0, l.z_min - l.w, 0.0, W), Vec3::Zero(), 1},
      {"bed_left_wall", y_box(l.xr1, 0.0, l.z_min - l.w, 0.0, W), Vec3::Zero(), 1},
      {"bed_floor", y_box(0.0, L, -t0 - l.w, -t0, W), Vec3::Zero(), 1},
      {"bed_right_wall", y_box(L, L + l.w, l.z_min - l.w, 0.0, W), Vec3::Zero(), 1},
      {"blade", y_box(l.xr0 - s.blade_thickness, l.xr0, s.blade_gap, s.blade_gap + s.blade_height, W), Vec3::Zero(),
       2},
  };
  scene.particles = place_on_grid(radii, Vec3(l.xr0, 0, l.piston_top), Vec3(l.xr1, W, l.grid_top), 0.05, 1.0, s.seed);
  return scene;
}

namespace {
// The first settle's scene: the reservoir alone (piston, its left wall, the separator to the
// bed), with the particles of recoating_scene(). Nothing in it depends on the bed, blade, dose
// or layer, so its result can be shared by runs that differ only in those (settling_key).
Scene reservoir_scene(const RecoatingSpec& s, const Layout& l, std::vector<Particle> particles) {
  Scene scene;
  const double W = s.bed_width, w = l.w;
  const double z_min = l.piston_top - 4 * w;
  scene.domain.lo = Vec3(l.xr0 - 2 * w, 0, z_min);
  scene.domain.hi = Vec3(l.xr1 + 2 * w, W, l.grid_top + 1e-4);
  scene.domain.periodic[1] = true;
  scene.materials = {s.material};
  scene.interactions = {s.particle_particle, s.particle_substrate.value_or(s.particle_particle)};
  scene.walls = {
      {"reservoir_piston", y_box(l.xr0, l.xr1, l.piston_top - w, l.piston_top, W), Vec3::Zero(), 1},
      {"reservoir_wall", y_box(l.xr0 - w, l.xr0, z_min - w, 0.0, W), Vec3::Zero(), 1},
      {"bed_left_wall", y_box(l.xr1, 0.0, z_min - w, 0.0, W), Vec3::Zero(), 1},
  };
  scene.particles = std::move(particles);
  return scene;
}

void put(std::ostringstream& o, const char* name, double v) { o << name << '=' << v << '\n'; }

void put_law(std::ostringstream& o, const char* prefix, const ContactLaw& c) {
  const std::string p = prefix;
  put(o, (p + ".normal.stiffness").c_str(), c.normal.stiffness);
  put(o, (p + ".normal.restitution").c_str(), c.normal.restitution);
  put(o, (p + ".normal.tension_cutoff").c_str(), c.normal.tension_cutoff);
  put(o, (p + ".tangential.friction").c_str(), c.tangential.friction);
  put(o, (p + ".tangential.stiffness_ratio").c_str(), c.tangential.stiffness_ratio);
  put(o, (p + ".tangential.slip_history").c_str(), static_cast<int>(c.tangential.slip_history));
  put(o, (p + ".rolling.law").c_str(), static_cast<int>(c.rolling.law));
  put(o, (p + ".rolling.viscous_coefficient").c_str(), c.rolling.viscous_coefficient);
  put(o, (p + ".rolling.friction").c_str(), c.rolling.friction);
  put(o, (p + ".rolling.stiffness_ratio").c_str(), c.rolling.stiffness_ratio);
  put(o, (p + ".adhesion.surface_energy").c_str(), c.adhesion.surface_energy);
  put(o, (p + ".adhesion.hamaker").c_str(), c.adhesion.hamaker);
  put(o, (p + ".adhesion.cutoff_force_fraction").c_str(), c.adhesion.cutoff_force_fraction);
}
}  // namespace

std::string settling_key(const RecoatingSpec& s) {
  std::ostringstream o;
  o.precision(17);
  o << "recoat settled bed v2\n";
  put(o, "particles", double(s.particles));
  o << "seed=" << s.seed << '\n';
  put(o, "psd.median_diameter", s.size_distribution.median_diameter);
  put(o, "psd.sigma", s.size_distribution.sigma);
  put(o, "psd.min_diameter", s.size_distribution.min_diameter);
  put(o, "psd.max_diameter", s.size_distribution.max_diameter);
  put(o, "psd.clamp", s.size_distribution.clamp);
  put(o, "material.density", s.material.density);
  put_law(o, "particle_particle", s.particle_particle);
  put_law(o, "particle_substrate", s.particle_substrate.value_or(s.particle_particle));
  put(o, "bed_width", s.bed_width);
  put(o, "reservoir_length", s.reservoir_length);
  put(o, "wall_thickness", s.wall_thickness);
  put(o, "settle_speed", s.settle_speed);
  put(o, "max_settle_time", s.max_settle_time);
  const SimulationOptions& n = s.options;
  put(o, "time_step", n.time_step);
  put(o, "time_step_factor", n.time_step_factor);
  put(o, "allow_unsafe_time_step", n.allow_unsafe_time_step);
  put(o, "threads", n.threads);  // sums are in thread order: the count changes the round-off
  put(o, "neighbor_search", static_cast<int>(n.neighbor_search));
  put(o, "skin", n.skin);
  put(o, "sort_particles", n.sort_particles);
  put(o, "max_relative_overlap", n.max_relative_overlap);
  put(o, "kinetic_energy_factor", n.kinetic_energy_factor);
  put(o, "energy_check_interval", double(n.energy_check_interval));
  put(o, "sleep.enabled", n.sleep.enabled);
  put(o, "sleep.speed", n.sleep.speed);
  put(o, "sleep.acceleration", n.sleep.acceleration);
  put(o, "sleep.window", n.sleep.window);
  put(o, "sleep.check_interval", double(n.sleep.check_interval));
  put(o, "sleep.wake_distance", n.sleep.wake_distance);
  return o.str();
}

RunPlan plan_recoating(const RecoatingSpec& s) {
  const Scene scene = recoating_scene(s);
  require_all_placed(scene, s);
  const Layout l = layout(s, particle_volume(scene.particles));
  // The whole scene has every law of the reservoir-only one, so its step is the smaller of the two.
  const double dt = planned_time_step(scene, s.options);
  const double chunk = double(kSettleChunk);
  const double settle = std::ceil(std::floor(s.max_settle_time / dt) / chunk) * chunk;
  // The automatic dose lifts the settled powder's top, somewhere above the domain floor, to
  // the bed edges and then by 1.5 layers.
  const double dose = s.dose > 0 ? s.dose : -l.z_min + 1.5 * s.nominal_thickness * s.bed_length / s.reservoir_length;
  const double steps =
      3 * settle + std::ceil(dose / (s.piston_speed * dt)) + std::ceil(blade_travel(s, l) / (s.blade_speed * dt));
  return RunPlan::of(dt, steps);
}

RecoatingResult run_recoating(const RecoatingSpec& s, const RecoatingProgress& progress, SettledBedStore* store) {
  Scene scene = recoating_scene(s);
  const double volume = particle_volume(scene.particles);
  const Layout l = layout(s, volume);
  require_all_placed(scene, s);
  RecoatingResult out;
  out.particles_total = scene.particles.size();
  out.domain = scene.domain;
  // The whole scene's walls at their starting places: where they stand during the first
  // settle, which runs in the reservoir's own scene.
  const std::vector<Wall> parked_walls = scene.walls;
  // Timed snapshots inside the first settle exist only where it is computed: no cache then.
  if (s.snapshot_interval > 0) store = nullptr;
  const std::string key = store ? settling_key(s) : std::string();
  std::optional<SettledBed> cached = store ? store->load(key) : std::nullopt;
  if (cached && cached->particles_placed != out.particles_total) cached.reset();  // not this spec's
  // The first settle runs in the reservoir's own scene; the process then continues in the
  // whole scene from its particles (a fresh Simulation, whether the bed was cached or not).
  std::unique_ptr<Simulation> reservoir_sim, process_sim;
  Simulation* sim = nullptr;
  if (!cached) {
    reservoir_sim = std::make_unique<Simulation>(reservoir_scene(s, l, scene.particles), s.options);
    sim = reservoir_sim.get();
  }
  double time_offset = 0.0;  // simulated time and steps of the first settle, once past it
  std::uint64_t steps_offset = 0;
  auto start_process = [&](const SettledBed& bed) {
    scene.particles.clear();
    for (std::size_t i = 0; i < bed.particles.size(); ++i) {
      Particle q;
      q.position = bed.particles.position[i];
      q.velocity = bed.particles.velocity[i];
      q.angular_velocity = bed.particles.angular_velocity[i];
      q.radius = bed.particles.radius[i];
      q.material = bed.particles.material[i];
      q.id = bed.particles.id[i];
      scene.particles.push_back(q);
    }
    process_sim = std::make_unique<Simulation>(std::move(scene), s.options);
    sim = process_sim.get();
    time_offset = bed.time;
    steps_offset = bed.steps;
    reservoir_sim.reset();
  };
  if (cached) start_process(*cached);
  out.time_step = sim->time_step();
  out.threads = sim->threads();
  out.settled_bed_reused = cached.has_value();
  const double dt = sim->time_step();
  auto walls_now = [&] {
    if (!process_sim) return parked_walls;
    std::vector<Wall> w;
    for (std::size_t i = 0; i < process_sim->wall_count(); ++i) w.push_back(process_sim->wall(i));
    return w;
  };
  constexpr std::size_t kStages = 5;
  std::size_t stage = 0;
  const char* stage_name = "settle";
  double next_snapshot = s.snapshot_interval;
  // Timed snapshots, checked between chunks of at most 500 steps (2 ms at the default step).
  auto maybe_snapshot = [&] {
    if (s.snapshot_interval <= 0) return;
    while (time_offset + sim->time() >= next_snapshot) {
      out.snapshots.push_back({std::string(stage_name) + " (timed)", time_offset + sim->time(), sim->snapshot(), walls_now()});
      next_snapshot += s.snapshot_interval;
    }
  };
  // Steps expected per stage for the overall fraction: settles start at max_settle_time / 4 and
  // later ones take the first settle's count; dose and spread are set when they are computed.
  const double travel = blade_travel(s, l);
  double expected[kStages] = {0.25 * s.max_settle_time / dt, 0.0, 0.25 * s.max_settle_time / dt,
                              travel / (s.blade_speed * dt), 0.25 * s.max_settle_time / dt};
  expected[1] = 1.5 * s.nominal_thickness * s.bed_length / s.reservoir_length / (s.piston_speed * dt);
  double done_before = 0;  // steps of the finished stages
  auto report = [&](const char* name, double fraction) {
    fraction = std::clamp(fraction, 0.0, 1.0);
    double total = done_before;
    for (std::size_t k = stage; k < kStages; ++k) total += expected[k];
    const double now = done_before + fraction * expected[stage];
    if (progress && !progress({name, fraction, stage, kStages, total > 0 ? std::min(1.0, now / total) : 0.0}))
      throw Cancelled();
  };
  auto finish_stage = [&](std::uint64_t steps_at_start) {
    const double steps = double(sim->steps_done() - steps_at_start);
    if (stage == 0) expected[2] = expected[4] = std::max(steps, 1.0);  // later settles ~ the first
    done_before += steps;
    expected[stage] = steps;
  };
  // Settle until the rms speed is below settle_speed, checked every `chunk` steps.
  auto settle = [&](const char* name) {
    stage_name = name;
    const std::uint64_t at_start = sim->steps_done();
    const std::uint64_t chunk = kSettleChunk, limit = static_cast<std::uint64_t>(s.max_settle_time / dt);
    const double start = std::max(rms_speed(*sim, s.material.density), 10 * s.settle_speed);
    for (std::uint64_t done = 0;; done += chunk) {
      const double v = rms_speed(*sim, s.material.density);
      // Progress: the rms speed's way down to settle_speed on a log scale (it rises while the
      // powder falls, so the fraction can step back).
      report(name, std::log(start / std::max(v, s.settle_speed)) / std::log(start / s.settle_speed));
      if (v < s.settle_speed && done > 0) break;
      if (done >= limit) {
        out.warnings.push_back(std::string(name) + ": not settled after max_settle_time (rms speed " + std::to_string(v) + " m/s)");
        break;
      }
      sim->run(chunk);
      maybe_snapshot();
    }
    expected[stage] = std::max(expected[stage], double(sim->steps_done() - at_start));
    report(name, 1.0);
    if (s.stage_snapshots) out.snapshots.push_back({name, time_offset + sim->time(), sim->snapshot(), walls_now()});
    finish_stage(at_start);
    ++stage;
  };
  auto move_wall = [&](const char* name, std::size_t wall, const Vec3& velocity, double distance) {
    stage_name = name;
    const std::uint64_t at_start = sim->steps_done();
    sim->set_wall_velocity(wall, velocity);
    const auto steps = static_cast<std::uint64_t>(std::ceil(distance / (velocity.norm() * dt)));
    expected[stage] = double(steps);
    bool midway = false;
    sim->run(steps, [&](const Progress& p) {
      report(name, p.fraction());
      maybe_snapshot();
      // The spread half done, for the process picture (within one callback interval of half).
      if (s.stage_snapshots && wall == kBlade && !midway && 2 * p.step >= p.total) {
        midway = true;
        out.snapshots.push_back({std::string(name) + " (midway)", time_offset + sim->time(), sim->snapshot(), walls_now()});
      }
      return true;
    }, 500);
    sim->set_wall_velocity(wall, Vec3::Zero());
    if (s.stage_snapshots) out.snapshots.push_back({name, time_offset + sim->time(), sim->snapshot(), walls_now()});
    finish_stage(at_start);
    ++stage;
  };

  SettledBed bed;
  if (cached) {
    bed = std::move(*cached);
    stage_name = "settle";
    expected[0] = expected[2] = expected[4] = std::max(double(bed.steps), 1.0);
    report("settle", 1.0);
    out.warnings.insert(out.warnings.end(), bed.warnings.begin(), bed.warnings.end());
    if (s.stage_snapshots) out.snapshots.push_back({"settle", bed.time, bed.particles, parked_walls});
    done_before += double(bed.steps);
    ++stage;
  } else {
    const std::size_t warned = out.warnings.size();
    settle("settle");
    bed.particles = sim->snapshot();
    bed.time = sim->time();
    bed.steps = sim->steps_done();
    bed.peak_overlap = sim->diagnostics().peak_relative_overlap;
    bed.particles_placed = out.particles_total;
    bed.warnings.assign(out.warnings.begin() + static_cast<std::ptrdiff_t>(warned), out.warnings.end());
    if (store) store->save(key, bed);
    start_process(bed);
  }
  out.peak_overlap = bed.peak_overlap;
  out.particles_lost = out.particles_total - bed.particles.size();  // left the reservoir's domain
  {  // bulk packing of the reservoir: middle half of the settled height, away from the walls
    const ParticleSnapshot& snap = bed.particles;
    std::vector<double> tops;
    for (std::size_t i = 0; i < snap.size(); ++i) tops.push_back(snap.position[i].z() + snap.radius[i]);
    std::sort(tops.begin(), tops.end());
    const double top = tops.empty() ? l.piston_top : tops[tops.size() * 95 / 100];
    const double h = top - l.piston_top;
    const Vec3 lo(l.xr0 + 0.1 * s.reservoir_length, 0, l.piston_top + 0.25 * h);
    const Vec3 hi(l.xr1 - 0.1 * s.reservoir_length, s.bed_width, l.piston_top + 0.75 * h);
    double v = 0;
    for (std::size_t i = 0; i < snap.size(); ++i)
      for (double image : {-s.bed_width, 0.0, s.bed_width})
        v += sphere_box_volume(snap.position[i] + Vec3(0, image, 0), snap.radius[i], lo, hi);
    out.reservoir_packing_fraction = h > 0 ? v / ((hi - lo).prod()) : 0.0;
    // Dose: bring the powder top to the bed edges, then 1.5 layers' worth (reservoir area scaled).
    const double dose = s.dose > 0 ? s.dose : -top + 1.5 * s.nominal_thickness * s.bed_length / s.reservoir_length;
    // A piston lifted past the bed edges means the reservoir holds less powder than the dose:
    // the blade (walls do not collide) then sweeps the whole reservoir, a different process.
    const double piston_above_edges = l.piston_top + std::max(dose, 0.0);
    if (piston_above_edges > 0) {
      std::ostringstream w;
      w << "dose: the piston top rises " << 1e6 * piston_above_edges
        << " um above the bed edges (blade gap " << 1e6 * s.blade_gap
        << " um): the reservoir holds less powder than the dose, the blade sweeps all of it; add particles or lower process.dose";
      out.warnings.push_back(w.str());
    }
    move_wall("dose", kPiston, Vec3(0, 0, s.piston_speed), std::max(dose, 0.0));
  }
  settle("settle_dose");
  move_wall("spread", kBlade, Vec3(s.blade_speed, 0, 0), travel);
  settle("settle_layer");

  // Measure in the bed, floor at z = -t0.
  const auto snap = sim->snapshot();
  LayerMetricsOptions m = s.metrics;
  m.floor_z = -s.nominal_thickness;
  m.nominal_thickness = s.nominal_thickness;
  m.window.x0 = s.window_x1 > s.window_x0 ? s.window_x0 : 0.2 * s.bed_length;
  m.window.x1 = s.window_x1 > s.window_x0 ? s.window_x1 : 0.8 * s.bed_length;
  m.window.y0 = 0;
  m.window.y1 = s.bed_width;
  m.window.periodic_y = s.bed_width;
  std::vector<Vec3> layer_x;
  std::vector<double> layer_r;
  for (std::size_t i = 0; i < snap.size(); ++i) {
    const Vec3& x = snap.position[i];
    if (x.x() >= 0 && x.x() <= s.bed_length && x.z() >= -s.nominal_thickness && x.z() <= s.blade_gap + s.size_distribution.max_diameter) {
      layer_x.push_back(x);
      layer_r.push_back(snap.radius[i]);
    }
  }
  out.particles_in_layer = layer_x.size();
  out.metrics = measure_layer(layer_x, layer_r, m);
  for (const auto& r : sim->removed()) {
    if (r.position.x() > s.bed_length + l.w) {
      ++out.particles_overflow;
    } else {
      ++out.particles_lost;
      out.lost_particles.push_back(r);
      out.lost_particles.back().time += time_offset;
    }
  }
  out.steps = steps_offset + sim->steps_done();
  out.peak_overlap = std::max(out.peak_overlap, sim->diagnostics().peak_relative_overlap);
  out.simulated_time = time_offset + sim->time();
  out.final_particles = snap;
  out.final_walls = walls_now();
  return out;
}

}  // namespace recoat
