// timestep_accuracy: the error of each time-step factor on observables that are not chaotic,
// against their analytic value or the dt -> 0 limit (issue 16, lever 1). The step is
// factor * sqrt(m_min / k_N) with m_min the smallest particle of the paper's powder (d = 20 um),
// so these are the worst-resolved contacts of a paper run.
//
//   ./build/bench/timestep_accuracy [--factors 0.1,0.2,0.3,0.4,0.5] [--stiffness 0.05]
//
// Prints one JSON document: per factor and observable the value, the reference and the
// relative error. Observables (docs/model.md sections 3-6):
//   pair_restitution, pair_contact_time: two d_min spheres, head-on at 0.01 m/s, e = 0.4 with the
//     tension cut-off (analytic: e_eff = 0.472 and the cut-off time, test_collision.cpp's formulas);
//   wall_restitution: a d_min sphere on a plane (m_eff = m: the stiffer contact, dt/t_c x sqrt 2);
//   adhesive_pair_rebound: the same pair with gamma_0 = 1e-4 J/m^2 at 0.2 m/s (reference: factor 0.01);
//   rolling_speed, slide_distance: a sphere set sliding on a plane with mu = 0.4 under gravity
//     comes to roll at 5/7 v0 after sliding (12/49) v0^2/(mu g) (solid sphere, no rolling resistance);
//   bed_rms_speed: 300 particles settled for 0.08 s onto a plane (gamma_0): the rms speed left,
//     against the sleep speed 2e-4 m/s (a step that heats the bed shows here).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "recoat/recoating.hpp"
#include "recoat/simulation.hpp"

using namespace recoat;

namespace {

constexpr double kDensity = 4430.0, kRmin = 10e-6, kG = 9.81;
constexpr double kAdhesiveSpeed = 0.2;  // [m/s] fast enough to rebound from gamma_0
double mass_of(double r) { return 4.0 / 3.0 * std::numbers::pi * r * r * r * kDensity; }

ContactLaw law(double k, double friction, double gamma) {
  ContactLaw l;
  l.normal = {k, 0.4, true};
  l.tangential.friction = friction;
  l.adhesion.surface_energy = gamma;
  return l;
}

Scene box(double side, double k, double friction, double gamma) {
  Scene s;
  s.domain.lo = Vec3::Constant(-side / 2);
  s.domain.hi = Vec3::Constant(side / 2);
  for (bool& p : s.domain.periodic) p = false;
  s.gravity = Vec3::Zero();
  s.interactions = {law(k, friction, gamma)};
  return s;
}

Particle sphere(std::uint64_t id, const Vec3& x, double r, const Vec3& v) {
  Particle p;
  p.id = id;
  p.position = x;
  p.radius = r;
  p.velocity = v;
  return p;
}

SimulationOptions options(double dt) {
  SimulationOptions o;
  o.time_step = dt;
  o.allow_unsafe_time_step = true;
  o.threads = 1;
  return o;
}

// Analytic cut-off collision of the unit oscillator (w0 = 1): rebound / v0 and duration * w0.
std::pair<double, double> analytic_cutoff(double e) {
  const double l = std::log(e), z = std::abs(l) / std::sqrt(l * l + M_PI * M_PI), wd = std::sqrt(1 - z * z);
  auto delta = [&](double t) { return std::exp(-z * t) * std::sin(wd * t) / wd; };
  auto rate = [&](double t) { return std::exp(-z * t) * (std::cos(wd * t) - z * std::sin(wd * t) / wd); };
  auto force = [&](double t) { return delta(t) + 2 * z * rate(t); };
  double a = 1.0, b = M_PI / wd;
  for (int it = 0; it < 200; ++it) {
    const double m = 0.5 * (a + b);
    (force(a) * force(m) <= 0 ? b : a) = m;
  }
  return {-rate(a), a + delta(a) / -rate(a)};
}

struct Collision {
  double restitution, duration;
};

// Head-on pair (or sphere on a plane) at relative speed v0; contact = gap < 0 (the force law's
// adhesive range is not counted as contact).
Collision collide(double dt, double k, double gamma, bool wall, double v0) {
  Scene s = box(1e-3, k, 0.0, gamma);
  const double r = kRmin, gap = 0.05e-6;
  if (wall) {
    s.walls.push_back(Wall{"plane", Plane{Vec3(0, 0, 0), Vec3::UnitZ()}, Vec3::Zero(), 0});
    s.particles = {sphere(0, Vec3(0, 0, r + gap), r, Vec3(0, 0, -v0))};
  } else {
    s.particles = {sphere(0, Vec3(-r - gap / 2, 0, 0), r, Vec3(v0 / 2, 0, 0)),
                   sphere(1, Vec3(r + gap / 2, 0, 0), r, Vec3(-v0 / 2, 0, 0))};
  }
  Simulation sim(s, options(dt));
  // Contact starts and ends where the gap, linear between steps, crosses zero (a step count
  // alone would carry an error of up to one step).
  double t_in = -1, t_out = -1, g_prev = gap;
  const std::uint64_t max_steps = static_cast<std::uint64_t>(2e-3 / dt);
  for (std::uint64_t n = 0; n < max_steps; ++n) {
    sim.step();
    const auto p = sim.snapshot();
    const double g = wall ? p.position[0].z() - r : (p.position[1] - p.position[0]).norm() - 2 * r;
    const double t_cross = sim.time() - dt * g / (g - g_prev);
    if (g_prev >= 0 && g < 0 && t_in < 0) t_in = t_cross;
    if (g_prev < 0 && g >= 0) t_out = t_cross;
    g_prev = g;
    if (t_out > 0 && g > 2e-6) break;  // beyond every force's reach: the rebound speed is final
  }
  const double contact = t_in >= 0 && t_out > t_in ? t_out - t_in : 0.0;
  const auto p = sim.snapshot();
  const double speed = wall ? p.velocity[0].z() : p.velocity[1].x() - p.velocity[0].x();
  return {speed / v0, contact};
}

// A sphere at rest on a plane under gravity, given v0 along x and no spin.
std::pair<double, double> slide(double dt, double k, double v0, double mu) {
  Scene s = box(4e-3, k, mu, 0.0);
  s.domain.lo = Vec3(-2e-3, -1e-4, 0);
  s.domain.hi = Vec3(2e-3, 1e-4, 1e-4);
  s.gravity = Vec3(0, 0, -kG);
  s.walls.push_back(Wall{"plane", Plane{Vec3(0, 0, 0), Vec3::UnitZ()}, Vec3::Zero(), 0});
  const double r = kRmin, sag = mass_of(r) * kG / k;  // start at the static overlap
  s.particles = {sphere(0, Vec3(-1.5e-3, 0, r - sag), r, Vec3(v0, 0, 0))};
  Simulation sim(s, options(dt));
  const double t_slide = 2 * v0 / (7 * mu * kG);
  sim.run(static_cast<std::uint64_t>(2 * t_slide / dt));
  const auto p = sim.snapshot();
  const double t = sim.time();
  const double s_slide = 12.0 / 49.0 * v0 * v0 / (mu * kG);
  const double expected = s_slide + 5.0 / 7.0 * v0 * (t - t_slide);
  return {p.velocity[0].x() / (5.0 / 7.0 * v0), (p.position[0].x() + 1.5e-3) / expected};
}

// rms speed of a small bed after settling for `settle` seconds (gamma_0, mu 0.4).
double settled_rms_speed(double dt, double k, double settle) {
  Scene s;
  s.domain.lo = Vec3(0, 0, 0);
  s.domain.hi = Vec3(0.3e-3, 0.3e-3, 0.6e-3);
  s.domain.periodic[0] = s.domain.periodic[1] = true;
  s.domain.periodic[2] = false;
  s.gravity = Vec3(0, 0, -kG);
  s.interactions = {law(k, 0.4, 1e-4)};
  s.walls.push_back(Wall{"substrate", Plane{Vec3(0, 0, 0), Vec3::UnitZ()}, Vec3::Zero(), 0});
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1);
  const int per_side = 6;
  const double pitch = 0.3e-3 / per_side;
  std::uint64_t id = 0;
  for (int layer = 0; id < 300; ++layer)
    for (int i = 0; i < per_side && id < 300; ++i)
      for (int j = 0; j < per_side && id < 300; ++j) {
        const double r = kRmin + (22e-6 - kRmin) * u(rng);
        const Vec3 x((i + 0.5) * pitch + 2e-6 * (u(rng) - 0.5), (j + 0.5) * pitch + 2e-6 * (u(rng) - 0.5),
                     30e-6 + layer * pitch);
        s.particles.push_back(sphere(id++, x, r, Vec3::Zero()));
      }
  Simulation sim(s, options(dt));
  sim.run(static_cast<std::uint64_t>(settle / dt));
  const auto p = sim.snapshot();
  double sum = 0;
  for (const auto& v : p.velocity) sum += v.squaredNorm();
  return std::sqrt(sum / static_cast<double>(p.size()));
}

std::vector<double> parse_list(const std::string& text) {
  std::vector<double> out;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) out.push_back(std::stod(item));
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<double> factors = {0.1, 0.2, 0.3, 0.4, 0.5};
  double k = 0.05;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string f = argv[a];
    if (f == "--factors") factors = parse_list(argv[a + 1]);
    else if (f == "--stiffness") k = std::stod(argv[a + 1]);
    else {
      std::fprintf(stderr, "usage: timestep_accuracy [--factors F,F,...] [--stiffness K]\n");
      return 2;
    }
  }
  const double t_unit = std::sqrt(mass_of(kRmin) / k);  // the step is factor * t_unit
  const auto [e_cut, tau_cut] = analytic_cutoff(0.4);
  const double w_pair = std::sqrt(k / (mass_of(kRmin) / 2)), w_wall = std::sqrt(k / mass_of(kRmin));
  // dt -> 0 references where no closed form is at hand.
  const double ref_dt = 0.01 * t_unit;
  const double adhesive_ref = collide(ref_dt, k, 1e-4, false, kAdhesiveSpeed).restitution;
  const double bed_ref = settled_rms_speed(0.05 * t_unit, k, 0.08);
  std::printf("{\n  \"stiffness\": %g,\n  \"step_unit\": %.6g,\n  \"references\": {\"pair_restitution\": %.6g, "
              "\"pair_contact_time\": %.6g, \"wall_restitution\": %.6g, \"adhesive_pair_rebound_at_0.01\": %.6g, "
              "\"rolling_speed\": 1, \"slide_distance\": 1, \"bed_rms_speed_at_0.05\": %.6g},\n  \"factors\": [\n",
              k, t_unit, e_cut, tau_cut / w_pair, e_cut, adhesive_ref, bed_ref);
  for (std::size_t i = 0; i < factors.size(); ++i) {
    const double dt = factors[i] * t_unit;
    const Collision pair = collide(dt, k, 0.0, false, 0.01), wall = collide(dt, k, 0.0, true, 0.01);
    const double adhesive = collide(dt, k, 1e-4, false, kAdhesiveSpeed).restitution;
    const auto [roll, distance] = slide(dt, k, 0.01, 0.4);
    const double bed = settled_rms_speed(dt, k, 0.08);
    std::printf("    {\"factor\": %g, \"time_step\": %.6g, \"pair_restitution\": %.6g, \"pair_restitution_error\": %.3g, "
                "\"pair_contact_time_error\": %.3g, \"wall_restitution\": %.6g, \"wall_restitution_error\": %.3g, "
                "\"adhesive_pair_rebound\": %.6g, \"adhesive_pair_rebound_error\": %.3g, \"rolling_speed_error\": %.3g, "
                "\"slide_distance_error\": %.3g, \"wall_contact_time_error\": %.3g, \"bed_rms_speed\": %.3g}%s\n",
                factors[i], dt, pair.restitution, pair.restitution / e_cut - 1, pair.duration * w_pair / tau_cut - 1,
                wall.restitution, wall.restitution / e_cut - 1, adhesive, adhesive / adhesive_ref - 1, roll - 1,
                distance - 1, wall.duration * w_wall / tau_cut - 1, bed, i + 1 < factors.size() ? "," : "");
    std::fflush(stdout);
  }
  std::printf("  ]\n}\n");
  return 0;
}
