// The packing run: particles poured into a periodic box on a substrate, settled, measured.
#include "recoat/packing_run.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "recoat/layer_metrics.hpp"
#include "process/stages.hpp"
#include "recoat/recoating.hpp"

namespace recoat {

std::vector<FieldError> validate(const PackingSpec& s) {
  std::vector<FieldError> e;
  auto positive = [&](const char* f, double v) {
    if (!(v > 0 && std::isfinite(v))) {
      std::ostringstream o;
      o << v;
      e.push_back({f, o.str(), "> 0 and finite"});
    }
  };
  positive("box.length", s.box_length);
  positive("box.width", s.box_width);
  positive("process.settle_speed", s.settle_speed);
  positive("process.max_settle_time", s.max_settle_time);
  positive("metrics.bin_height", s.bin_height);
  if (s.particles < 1) e.push_back({"powder.particles", "0", ">= 1"});
  return e;
}

namespace {

// The box on its substrate with the particles (of a valid spec) on a grid above it.
Scene packing_scene(const PackingSpec& s, const std::vector<double>& radii) {
  // Start about ten layers high at most per column height: wider boxes pour lower.
  const double pitch = s.size_distribution.max_diameter * 1.05;
  const double per_layer = std::floor(s.box_length / pitch) * std::floor(s.box_width / pitch);
  const double height = pitch * (std::ceil(s.particles / std::max(1.0, per_layer)) + 1);
  Scene scene;
  scene.domain.lo = Vec3(0, 0, -1e-4);
  scene.domain.hi = Vec3(s.box_length, s.box_width, height + 1e-4);
  scene.domain.periodic[0] = scene.domain.periodic[1] = true;
  scene.domain.periodic[2] = false;
  scene.materials = {s.material};
  scene.interactions = {s.particle_particle, s.particle_substrate.value_or(s.particle_particle)};
  scene.walls = {{"substrate", Plane{Vec3::Zero(), Vec3::UnitZ()}, Vec3::Zero(), 1}};
  scene.particles = place_on_grid(radii, Vec3::Zero(), Vec3(s.box_length, s.box_width, height), 0.05, 1.0, s.seed);
  if (scene.particles.size() < s.particles)
    throw InvalidScene({{"powder.particles", std::to_string(s.particles), "fewer: the starting grid is full"}});
  return scene;
}

}  // namespace

RunPlan plan_packing(const PackingSpec& s) {
  if (auto e = validate(s); !e.empty()) throw InvalidScene(std::move(e));
  const Scene scene = packing_scene(s, sample_radii(s.size_distribution, s.particles, s.seed));
  const double dt = planned_time_step(scene, s.options);
  return RunPlan::of(dt, process::settle_step_bound(s.max_settle_time, dt));
}

PackingResult run_packing(const PackingSpec& s, const std::function<bool(double)>& progress) {
  if (auto e = validate(s); !e.empty()) throw InvalidScene(std::move(e));
  Scene scene = packing_scene(s, sample_radii(s.size_distribution, s.particles, s.seed));
  PackingResult out;
  out.walls = scene.walls;
  out.domain = scene.domain;
  Simulation sim(std::move(scene), s.options);
  out.time_step = sim.time_step();
  out.threads = sim.threads();
  RecoatingProgress stage_progress;
  if (progress) stage_progress = [&](const RecoatingStage& st) { return progress(std::min(0.99, st.overall)); };
  process::StageRunner stages({0.25 * s.max_settle_time / sim.time_step()}, stage_progress, {false, 0.0});
  stages.attach(sim, 0.0, [&] { return out.walls; });
  stages.settle("settle", s.settle_speed, s.max_settle_time, s.material.density);
  out.warnings = std::move(stages.warnings);
  out.particles = sim.snapshot();
  const auto& p = out.particles;
  std::vector<double> tops;
  for (std::size_t i = 0; i < p.size(); ++i) tops.push_back(p.position[i].z() + p.radius[i]);
  std::sort(tops.begin(), tops.end());
  out.bed_height = tops.empty() ? 0.0 : tops[tops.size() * 95 / 100];
  // Exact volumes in horizontal slabs over the whole periodic area (images across x and y).
  auto slab = [&](double z0, double z1) {
    double v = 0;
    for (std::size_t i = 0; i < p.size(); ++i)
      for (double ix : {-s.box_length, 0.0, s.box_length})
        for (double iy : {-s.box_width, 0.0, s.box_width})
          v += sphere_box_volume(p.position[i] + Vec3(ix, iy, 0), p.radius[i], Vec3(0, 0, z0),
                                 Vec3(s.box_length, s.box_width, z1));
    return v / (s.box_length * s.box_width * (z1 - z0));
  };
  for (double z = 0; z < tops.back(); z += s.bin_height) out.profile.push_back({z, z + s.bin_height, slab(z, z + s.bin_height)});
  if (out.bed_height > 0) out.bulk_packing_fraction = slab(0.25 * out.bed_height, 0.75 * out.bed_height);
  out.coordination_number = sim.diagnostics().coordination_number;
  out.steps = sim.steps_done();
  out.simulated_time = sim.time();
  if (progress) progress(1.0);
  return out;
}

}  // namespace recoat
