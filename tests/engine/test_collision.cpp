// Binary normal collisions against the linear damped oscillator (docs/model.md section 3):
//   delta(t) = v0/w_d exp(-zeta w0 t) sin(w_d t),  w0 = sqrt(k/m_eff),  w_d = w0 sqrt(1 - zeta^2),
// so without the tension cut-off the contact lasts pi/w_d and the restitution is exactly e;
// with the cut-off the force vanishes at w0 t = 2.681 (for e = 0.4) and the pair coasts apart
// with e_eff = 0.472 (docs/model.md). The expected numbers are computed here from these formulas.
#include <gtest/gtest.h>

#include <cmath>

#include "scenes.hpp"

namespace recoat::test {
namespace {

struct Outcome {
  double restitution = 0.0;
  double duration = 0.0;
};

// Analytic cut-off collision (unit oscillator, w0 = 1): time the force k delta + d delta' reaches
// zero, and the rebound speed / duration after coasting out of the remaining overlap.
Outcome analytic_cutoff(double e) {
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

// Two equal spheres (ids 0 and 1, along x), or sphere 0 and a plane below it, `gap` apart and
// approaching at v0.
Scene approach(bool with_wall, const ContactLaw& law, double r, double v0, double gap = 0.1e-6) {
  Scene s = empty_scene();
  s.interactions = {law};
  if (with_wall) {
    s.walls.push_back(floor_plane(0.0));
    s.particles = {sphere(0, Vec3(0, 0, r + gap), r, Vec3(0, 0, -v0))};
  } else {
    s.particles = {sphere(0, Vec3(-r - gap / 2, 0, 0), r, Vec3(v0 / 2, 0, 0)),
                   sphere(1, Vec3(r + gap / 2, 0, 0), r, Vec3(-v0 / 2, 0, 0))};
  }
  return s;
}

// The collision of approach(); dt = critical/50.
Outcome collide(bool with_wall, bool cutoff, double r = 17e-6, double v0 = 0.01) {
  const Scene s = approach(with_wall, normal_only(0.05, 0.4, cutoff), r, v0);
  SimulationOptions o;
  o.time_step = 0.2 * std::sqrt(mass_of(r) / 0.05) / 50;
  Simulation sim(s, o);
  auto gap_now = [&] {
    const auto p = sim.snapshot();
    return with_wall ? p.position[0].z() - r : (p.position[1] - p.position[0]).norm() - 2 * r;
  };
  auto speed = [&] {  // separation speed
    const auto p = sim.snapshot();
    return with_wall ? p.velocity[0].z() : p.velocity[1].x() - p.velocity[0].x();
  };
  std::uint64_t in_contact = 0;
  bool touched = false;
  for (int step = 0; step < 200000; ++step) {
    sim.step();
    const bool now = gap_now() < 0;
    touched = touched || now;
    in_contact += now;
    if (touched && !now) break;
  }
  EXPECT_TRUE(touched);
  return {speed() / v0, in_contact * sim.time_step()};
}

double contact_time(double k, double m_eff, double e) {
  const double l = std::log(e), z = std::abs(l) / std::sqrt(l * l + M_PI * M_PI);
  return M_PI / (std::sqrt(k / m_eff) * std::sqrt(1 - z * z));
}

TEST(Collision, PairWithoutCutoffRestoresNominalRestitutionAndHalfPeriod) {
  const double r = 17e-6, m_eff = mass_of(r) / 2;
  const Outcome o = collide(false, false, r);
  EXPECT_NEAR(o.restitution, 0.400, 0.400 * 0.005);
  // Two 34 um spheres at k_N = 0.05 N/m: 98.8 us (docs/model.md section 3).
  EXPECT_NEAR(contact_time(0.05, m_eff, 0.4), 98.8e-6, 0.1e-6);
  EXPECT_NEAR(o.duration, contact_time(0.05, m_eff, 0.4), 0.005 * contact_time(0.05, m_eff, 0.4));
}

TEST(Collision, PairWithCutoffReboundsAt0472) {
  const double r = 17e-6, m_eff = mass_of(r) / 2;
  const Outcome expect = analytic_cutoff(0.4);
  EXPECT_NEAR(expect.restitution, 0.472, 0.0005);  // the value docs/model.md quotes
  const Outcome o = collide(false, true, r);
  EXPECT_NEAR(o.restitution, expect.restitution, 0.005 * expect.restitution);
  const double t_expect = expect.duration / std::sqrt(0.05 / m_eff);
  EXPECT_NEAR(o.duration, t_expect, 0.005 * t_expect);
}

TEST(Collision, WallWithAndWithoutCutoff) {
  const double r = 10e-6, m_eff = mass_of(r);  // wall: m_eff = m_i
  const Outcome off = collide(true, false, r);
  EXPECT_NEAR(off.restitution, 0.400, 0.400 * 0.005);
  EXPECT_NEAR(off.duration, contact_time(0.05, m_eff, 0.4), 0.005 * contact_time(0.05, m_eff, 0.4));
  const Outcome on = collide(true, true, r);
  EXPECT_NEAR(on.restitution, analytic_cutoff(0.4).restitution, 0.005 * 0.472);
}

// The deepest overlap of a damped oscillator, delta_max = v0/w_d exp(-zeta w0 t*) sin(w_d t*) at
// tan(w_d t*) = w_d / (zeta w0), and where the run records it: which contact, when, the centre.
TEST(Collision, OverlapPeakIsTheDeepestPointOfTheContactAndNamesIt) {
  const double r = 17e-6, v0 = 0.01, gap = 0.1e-6, k = 0.05, e = 0.4;
  const double l = std::log(e), z = std::abs(l) / std::sqrt(l * l + M_PI * M_PI);
  for (bool with_wall : {true, false}) {
    SCOPED_TRACE(with_wall ? "sphere on a plane" : "two spheres");
    const double m_eff = with_wall ? mass_of(r) : mass_of(r) / 2, w0 = std::sqrt(k / m_eff);
    const double wd = w0 * std::sqrt(1 - z * z), t_star = std::atan(wd / (z * w0)) / wd;
    const double delta_max = v0 / wd * std::exp(-z * w0 * t_star) * std::sin(wd * t_star);
    SimulationOptions o;
    o.time_step = 0.2 * std::sqrt(mass_of(r) / k) / 50;
    Simulation sim(approach(with_wall, normal_only(k, e, false), r, v0, gap), o);
    sim.run(static_cast<std::uint64_t>(3 * M_PI / wd / o.time_step));
    const OverlapPeak pk = sim.overlap_peak();
    EXPECT_NEAR(pk.relative, delta_max / r, 0.01 * delta_max / r);
    EXPECT_DOUBLE_EQ(pk.relative, sim.diagnostics().peak_relative_overlap);
    EXPECT_NEAR(pk.time, gap / v0 + t_star, 0.02 * t_star);
    if (with_wall) {
      EXPECT_EQ(pk.particle_id, 0u);
      EXPECT_EQ(pk.partner_id, -1);
      ASSERT_EQ(pk.wall, 0);
      EXPECT_EQ(sim.wall(0).name, "substrate");
      EXPECT_NEAR(pk.position[2], r - delta_max, 0.01 * delta_max);
    } else {
      EXPECT_EQ(pk.wall, -1);
      EXPECT_EQ(pk.particle_id + static_cast<std::uint64_t>(pk.partner_id), 1u);  // the pair 0, 1
      EXPECT_NEAR(std::abs(pk.position[0]), r - delta_max / 2, 0.01 * delta_max);
    }
  }
}

TEST(Collision, RestitutionErrorIsFirstOrderInTimeStep) {
  // Dampers see half-step velocities (docs/model.md Q11): the error must shrink about linearly.
  auto error_at = [](double fraction) {
    const double r = 17e-6;
    Scene s = empty_scene();
    s.interactions = {normal_only(0.05, 0.4, false)};
    s.particles = {sphere(0, Vec3(-r - 5e-8, 0, 0), r, Vec3(0.005, 0, 0)),
                   sphere(1, Vec3(r + 5e-8, 0, 0), r, Vec3(-0.005, 0, 0))};
    SimulationOptions o;
    o.time_step = 0.2 * std::sqrt(mass_of(r) / 0.05) * fraction;
    Simulation sim(s, o);
    sim.run(static_cast<std::uint64_t>(3 * 98.8e-6 / o.time_step));
    const auto p = sim.snapshot();
    return std::abs((p.velocity[1].x() - p.velocity[0].x()) / 0.01 - 0.4);
  };
  const double coarse = error_at(0.5), fine = error_at(0.125);
  EXPECT_GT(coarse, 0.0);
  EXPECT_LT(fine, coarse / 2.5);  // 4x smaller step: at least 2.5x smaller error
}

}  // namespace
}  // namespace recoat::test
