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

RecoatingResult run_recoating(const RecoatingSpec& s, const RecoatingProgress& progress) {
  Scene scene = recoating_scene(s);
  double volume = 0;
  for (const auto& p : scene.particles) volume += 4.0 / 3.0 * std::numbers::pi * std::pow(p.radius, 3);
  const Layout l = layout(s, volume);
  if (scene.particles.size() < s.particles)
    throw InvalidScene({{"particles", std::to_string(s.particles),
                         "<= " + std::to_string(scene.particles.size()) + " (the reservoir grid is full)"}});
  RecoatingResult out;
  out.particles_total = scene.particles.size();
  Simulation sim(std::move(scene), s.options);
  out.time_step = sim.time_step();
  out.threads = sim.threads();
  const double dt = sim.time_step();
  constexpr std::size_t kStages = 5;
  std::size_t stage = 0;
  const char* stage_name = "settle";
  double next_snapshot = s.snapshot_interval;
  // Timed snapshots, checked between chunks of at most 500 steps (2 ms at the default step).
  auto maybe_snapshot = [&] {
    if (s.snapshot_interval <= 0) return;
    while (sim.time() >= next_snapshot) {
      out.snapshots.push_back({std::string(stage_name) + " (timed)", sim.time(), sim.snapshot()});
      next_snapshot += s.snapshot_interval;
    }
  };
  // Steps expected per stage for the overall fraction: settles start at max_settle_time / 4 and
  // later ones take the first settle's count; dose and spread are set when they are computed.
  const double travel = (s.bed_length + l.w + s.blade_travel_past_bed) - (l.xr0 - s.blade_thickness);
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
    const double steps = double(sim.steps_done() - steps_at_start);
    if (stage == 0) expected[2] = expected[4] = std::max(steps, 1.0);  // later settles ~ the first
    done_before += steps;
    expected[stage] = steps;
  };
  // Settle until the rms speed is below settle_speed, checked every `chunk` steps.
  auto settle = [&](const char* name) {
    stage_name = name;
    const std::uint64_t at_start = sim.steps_done();
    const std::uint64_t chunk = 500, limit = static_cast<std::uint64_t>(s.max_settle_time / dt);
    const double start = std::max(rms_speed(sim, s.material.density), 10 * s.settle_speed);
    for (std::uint64_t done = 0;; done += chunk) {
      const double v = rms_speed(sim, s.material.density);
      // Progress: the rms speed's way down to settle_speed on a log scale (it rises while the
      // powder falls, so the fraction can step back).
      report(name, std::log(start / std::max(v, s.settle_speed)) / std::log(start / s.settle_speed));
      if (v < s.settle_speed && done > 0) break;
      if (done >= limit) {
        out.warnings.push_back(std::string(name) + ": not settled after max_settle_time (rms speed " + std::to_string(v) + " m/s)");
        break;
      }
      sim.run(chunk);
      maybe_snapshot();
    }
    expected[stage] = std::max(expected[stage], double(sim.steps_done() - at_start));
    report(name, 1.0);
    if (s.stage_snapshots) out.snapshots.push_back({name, sim.time(), sim.snapshot()});
    finish_stage(at_start);
    ++stage;
  };
  auto move_wall = [&](const char* name, std::size_t wall, const Vec3& velocity, double distance) {
    stage_name = name;
    const std::uint64_t at_start = sim.steps_done();
    sim.set_wall_velocity(wall, velocity);
    const auto steps = static_cast<std::uint64_t>(std::ceil(distance / (velocity.norm() * dt)));
    expected[stage] = double(steps);
    sim.run(steps, [&](const Progress& p) {
      report(name, p.fraction());
      maybe_snapshot();
      return true;
    }, 500);
    sim.set_wall_velocity(wall, Vec3::Zero());
    if (s.stage_snapshots) out.snapshots.push_back({name, sim.time(), sim.snapshot()});
    finish_stage(at_start);
    ++stage;
  };

  settle("settle");
  {  // bulk packing of the reservoir: middle half of the settled height, away from the walls
    const auto snap = sim.snapshot();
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
    move_wall("dose", kPiston, Vec3(0, 0, s.piston_speed), std::max(dose, 0.0));
  }
  settle("settle_dose");
  move_wall("spread", kBlade, Vec3(s.blade_speed, 0, 0), travel);
  settle("settle_layer");

  // Measure in the bed, floor at z = -t0.
  const auto snap = sim.snapshot();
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
  for (const auto& r : sim.removed())
    (r.position.x() > s.bed_length + l.w ? out.particles_overflow : out.particles_lost) += 1;
  out.steps = sim.steps_done();
  out.peak_overlap = sim.diagnostics().peak_relative_overlap;
  out.simulated_time = sim.time();
  out.final_particles = snap;
  return out;
}

}  // namespace recoat
