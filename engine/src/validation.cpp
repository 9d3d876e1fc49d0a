// Checks a Scene and SimulationOptions once, before any work, and lists every problem by
// field path, value and allowed range. Nothing is clamped.
#include "validation.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>
#include <unordered_set>

#include "contact/law.hpp"
#include "recoat/errors.hpp"
#include "recoat/simulation.hpp"

namespace recoat {
namespace {

std::string text(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}
std::string text(const Vec3& v) { return "[" + text(v[0]) + ", " + text(v[1]) + ", " + text(v[2]) + "]"; }

struct Collector {
  std::vector<FieldError> errors;
  void add(std::string field, std::string value, std::string allowed) {
    errors.push_back({std::move(field), std::move(value), std::move(allowed)});
  }
  void positive(const std::string& f, double v) { if (!(v > 0.0 && std::isfinite(v))) add(f, text(v), "> 0 and finite"); }
  void non_negative(const std::string& f, double v) { if (!(v >= 0.0 && std::isfinite(v))) add(f, text(v), ">= 0 and finite"); }
  void in_closed(const std::string& f, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi)) add(f, text(v), "[" + text(lo) + ", " + text(hi) + "]");
  }
  void finite(const std::string& f, const Vec3& v) { if (!v.allFinite()) add(f, text(v), "finite"); }
};

void check_law(Collector& c, const std::string& at, const ContactLaw& law) {
  c.positive(at + ".normal.stiffness", law.normal.stiffness);
  c.in_closed(at + ".normal.restitution", law.normal.restitution, 0.0, 1.0);
  c.non_negative(at + ".tangential.friction", law.tangential.friction);
  if (law.tangential.friction > 0.0) c.positive(at + ".tangential.stiffness_ratio", law.tangential.stiffness_ratio);
  c.non_negative(at + ".rolling.viscous_coefficient", law.rolling.viscous_coefficient);
  c.non_negative(at + ".rolling.friction", law.rolling.friction);
  if (law.rolling.law == RollingLaw::spring && law.rolling.friction > 0.0)
    c.positive(at + ".rolling.stiffness_ratio", law.rolling.stiffness_ratio);
  c.non_negative(at + ".adhesion.surface_energy", law.adhesion.surface_energy);
  if (law.adhesion.surface_energy > 0.0) {
    c.positive(at + ".adhesion.hamaker", law.adhesion.hamaker);
    const double f = law.adhesion.cutoff_force_fraction;
    if (!(f > 0.0 && f < 1.0)) c.add(at + ".adhesion.cutoff_force_fraction", text(f), "(0, 1)");
  }
}

}  // namespace

InvalidScene::InvalidScene(std::vector<FieldError> errors)
    : std::invalid_argument([&] {
        std::string m = "invalid scene:";
        for (const auto& e : errors) m += " " + e.field + " = " + e.value + " (allowed: " + e.allowed + ");";
        return m;
      }()),
      errors_(std::move(errors)) {}

UnstableRun::UnstableRun(Diagnosis d)
    : std::runtime_error("unstable run (" + d.check + ") at step " + std::to_string(d.step) + ", t = " +
                         text(d.time) + " s: " + d.message + ". Hint: " + d.hint),
      diagnosis_(std::move(d)) {}

namespace detail {

double critical_time_step(const Scene& scene) {
  double m_min = INFINITY, k_max = 0.0;
  for (const auto& p : scene.particles) {
    if (p.material < 0 || p.material >= static_cast<int>(scene.materials.size())) continue;
    m_min = std::min(m_min, 4.0 / 3.0 * std::numbers::pi * std::pow(p.radius, 3) * scene.materials[p.material].density);
  }
  // The normal law's own damping ratio (critical, 1, at e = 0).
  const auto zeta = [](double e) { return damping_ratio(e); };
  double zeta_max = 0.0;
  for (const auto& law : scene.interactions) {
    k_max = std::max(k_max, law.normal.stiffness);
    zeta_max = std::max(zeta_max, zeta(law.normal.restitution));
  }
  if (!(k_max > 0.0) || !std::isfinite(m_min)) return INFINITY;
  // A small particle with n contacts feels the sum of their dashpots, and the explicit kick is
  // stable only while dt * sum(c) / m stays below about 1: with the paper's e = 0.4 the spring
  // bound governs, a more strongly damped law shrinks the step in proportion (e = 0.01 at
  // 0.2 sqrt(m/k) was stopped by the energy guard in bench/stress.py; at 0.1 it runs).
  return 0.2 * std::sqrt(m_min / k_max) * std::min(1.0, zeta(0.4) / zeta_max);
}

double effective_skin(const Scene& scene, const SimulationOptions& options) {
  if (options.skin > 0.0) return options.skin;
  double r_min = INFINITY;
  for (const auto& p : scene.particles) r_min = std::min(r_min, p.radius);
  return std::isfinite(r_min) ? 0.5 * r_min : 0.0;
}

}  // namespace detail

// Fields are named by their paths in the JSON specs (the custom kind's particles, walls and
// numerics; every kind's numerics): the names a user wrote.
std::vector<FieldError> validate(const Scene& scene, const SimulationOptions& opt) {
  Collector c;
  const Domain& d = scene.domain;
  c.finite("domain.lo", d.lo);
  c.finite("domain.hi", d.hi);
  for (int a = 0; a < 3; ++a)
    if (!(d.hi[a] > d.lo[a])) c.add("domain.hi", text(d.hi), "> domain.lo = " + text(d.lo) + " in every component");
  for (std::size_t k = 0; k < d.sinks.size(); ++k) {
    const std::string at = "domain.sinks[" + std::to_string(k) + "]";
    c.finite(at + ".lo", d.sinks[k].lo);
    c.finite(at + ".hi", d.sinks[k].hi);
    for (int a = 0; a < 3; ++a)
      if (!d.periodic[a] && !(d.sinks[k].hi[a] > d.sinks[k].lo[a]))
        c.add(at + ".hi", text(d.sinks[k].hi), "> " + at + ".lo = " + text(d.sinks[k].lo) + " along every non-periodic direction");
  }
  c.finite("gravity", scene.gravity);
  static const char* axis[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a)
    if (d.periodic[a] && scene.gravity[a] != 0.0)
      c.add(std::string("gravity.") + axis[a], text(scene.gravity[a]), "0 along a periodic direction");

  if (scene.materials.empty()) c.add("materials", "[]", "at least one material");
  for (std::size_t m = 0; m < scene.materials.size(); ++m)
    c.positive("materials[" + std::to_string(m) + "].density", scene.materials[m].density);
  if (scene.interactions.empty()) c.add("interactions", "[]", "at least the particle-particle law");
  for (std::size_t k = 0; k < scene.interactions.size(); ++k)
    check_law(c, "interactions[" + std::to_string(k) + "]", scene.interactions[k]);

  if (scene.particles.empty()) c.add("particles", "[]", "at least one particle");
  std::unordered_set<std::uint64_t> ids;
  double r_max = 0.0;
  const std::size_t max_listed = 20;  // a broken generator should not produce a million errors
  std::size_t bad_particles = 0;
  for (std::size_t i = 0; i < scene.particles.size(); ++i) {
    const Particle& p = scene.particles[i];
    const std::string at = "particles[" + std::to_string(i) + "]";
    const std::size_t before = c.errors.size();
    c.positive(at + ".radius", p.radius);
    c.finite(at + ".position", p.position);
    c.finite(at + ".velocity", p.velocity);
    c.finite(at + ".angular_velocity", p.angular_velocity);
    if (p.material < 0 || p.material >= static_cast<int>(scene.materials.size()))
      c.add(at + ".material", std::to_string(p.material), "0 .. " + std::to_string(scene.materials.size()) + " - 1");
    if (p.position.allFinite())
      for (int a = 0; a < 3; ++a)
        if (p.position[a] < d.lo[a] || p.position[a] > d.hi[a]) {
          c.add(at + ".position", text(p.position), "inside the domain " + text(d.lo) + " .. " + text(d.hi));
          break;
        }
    if (!ids.insert(p.id).second) c.add(at + ".id", std::to_string(p.id), "unique");
    if (std::isfinite(p.radius)) r_max = std::max(r_max, p.radius);
    if (c.errors.size() > before && ++bad_particles >= max_listed) {
      c.add("particles", std::to_string(scene.particles.size()) + " particles", "(listing stopped after 20 bad particles)");
      break;
    }
  }
  for (std::size_t w = 0; w < scene.walls.size(); ++w) {
    const Wall& wall = scene.walls[w];
    const std::string at = "walls[" + std::to_string(w) + "]";
    c.finite(at + ".velocity", wall.velocity);
    if (wall.interaction < 0 || wall.interaction >= static_cast<int>(scene.interactions.size()))
      c.add(at + ".interaction", std::to_string(wall.interaction),
            "0 .. " + std::to_string(scene.interactions.size()) + " - 1");
    if (const auto* pl = std::get_if<Plane>(&wall.shape)) {
      c.finite(at + ".plane.point", pl->point);
      if (!(pl->normal.allFinite() && pl->normal.norm() > 0.0)) c.add(at + ".plane.normal", text(pl->normal), "non-zero");
    } else {
      const auto& b = std::get<Box>(wall.shape);
      c.finite(at + ".box.lo", b.lo);
      c.finite(at + ".box.hi", b.hi);
      if (!(b.hi.array() > b.lo.array()).all()) c.add(at + ".box.hi", text(b.hi), "> box.lo = " + text(b.lo));
    }
  }

  c.non_negative("numerics.time_step", opt.time_step);
  c.non_negative("numerics.skin", opt.skin);
  if (opt.threads < 0) c.add("numerics.threads", std::to_string(opt.threads), ">= 0 (0 = OpenMP default)");
  c.positive("numerics.max_relative_overlap", opt.max_relative_overlap);
  if (!(opt.kinetic_energy_factor > 1.0)) c.add("numerics.kinetic_energy_factor", text(opt.kinetic_energy_factor), "> 1");
  if (opt.energy_check_interval < 1) c.add("numerics.energy_check_interval", "0", ">= 1");
  c.non_negative("numerics.rest_speed", opt.rest_speed);
  if (!(opt.time_step_factor > 0.0 && opt.time_step_factor <= (opt.allow_unsafe_time_step ? 2.0 : 0.2)))
    c.add("numerics.time_step_factor", text(opt.time_step_factor),
          opt.allow_unsafe_time_step ? "(0, 2]" : "(0, 0.2] (set allow_unsafe_time_step for more)");
  if (opt.sleep.enabled && opt.force_path == ForcePath::reference)
    c.add("numerics.sleep.enabled", "true", "false with the reference force path (it evaluates every pair)");
  if (opt.sleep.enabled) {
    c.positive("numerics.sleep.speed", opt.sleep.speed);
    c.positive("numerics.sleep.acceleration", opt.sleep.acceleration);
    c.positive("numerics.sleep.window", opt.sleep.window);
    c.non_negative("numerics.sleep.wake_distance", opt.sleep.wake_distance);
    if (opt.sleep.check_interval < 1) c.add("numerics.sleep.check_interval", "0", ">= 1 step");
  }
  if (!c.errors.empty()) return c.errors;

  // Checks that need a valid scene.
  const double bound = detail::critical_time_step(scene);
  if (opt.time_step > bound && !opt.allow_unsafe_time_step)
    c.add("numerics.time_step", text(opt.time_step),
          "<= " + text(bound) + " s = 0.2*sqrt(m_min/k_N) (shortened for strong damping) for this scene (set allow_unsafe_time_step to override)");
  const detail::ResolvedLaw pp(scene.interactions[0]);
  const double range = 2.0 * r_max + pp.reach() + detail::effective_skin(scene, opt);
  for (int a = 0; a < 3; ++a)
    if (d.periodic[a] && d.hi[a] - d.lo[a] < 2.0 * range)
      c.add(std::string("domain.hi.") + axis[a], text(d.hi[a]),
            ">= domain.lo + " + text(2.0 * range) + " m (twice the pair range 2 R_max + adhesion reach + skin) along a periodic direction");
  return c.errors;
}

}  // namespace recoat
