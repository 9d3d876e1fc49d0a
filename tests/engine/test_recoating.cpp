// The recoating process end to end on a bed small enough for CI (1 x 0.3 mm, t0 = 100 um), with
// the paper's reference powder (gamma_0) and blade speed (10 mm/s).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "recoat/layer_metrics.hpp"
#include "recoat/recoating.hpp"
#include "beds.hpp"
#include "process/layout.hpp"

namespace recoat {
namespace {
using test::small_bed;


TEST(Recoating, SmallBedGivesPlausibleLayerAndLosesNothing) {
  const RecoatingSpec spec = small_bed();
  std::vector<RecoatingStage> seen;
  const RecoatingResult a = run_recoating(spec, [&](const RecoatingStage& st) {
    seen.push_back(st);
    return true;
  });
  const LayerMetrics& m = a.metrics;
  EXPECT_GT(m.packing_fraction.mean(), 0.0);
  EXPECT_LT(m.packing_fraction.mean(), 0.74);  // below the densest sphere packing
  EXPECT_GT(m.layer_height, 0.0);
  EXPECT_LE(m.layer_height, spec.nominal_thickness + spec.blade_gap);
  EXPECT_GT(m.layer_height, 0.5 * spec.nominal_thickness);  // a layer was spread, not a trace
  EXPECT_GT(a.reservoir_packing_fraction, 0.4);
  EXPECT_LT(a.reservoir_packing_fraction, 0.74);
  EXPECT_EQ(a.particles_total, 1300u);
  EXPECT_GT(a.particles_in_layer, 100u);
  // Every particle is accounted for: still in the domain, in the overflow pit, or lost.
  EXPECT_EQ(a.final_particles.size() + a.particles_overflow + a.particles_lost, a.particles_total);
  // The overflow pit below 1.5 d_max under the bed's top is a sink: what falls in is counted
  // and gone, none of it is simulated on to the domain floor.
  EXPECT_GT(a.particles_overflow, 0u);
  const double x_pit = spec.bed_length + spec.wall_thickness, z_sink = -1.5 * spec.size_distribution.max_diameter;
  for (const Vec3& x : a.final_particles.position) EXPECT_FALSE(x.x() > x_pit && x.z() < z_sink) << x.transpose();
  // Nothing leaks through a floor or a wall. Particles are lost only when the blade throws one
  // out over the walls: squeezed under it on a wall top and released as its trailing edge
  // passes (ARCHITECTURE.md, "Where losses come from"), a rare event whose count depends on the
  // realization (0 to 2 here as the summation order changed; 0-2 per run of the 4,000-particle
  // quick scene in the 56 runs of bench/results/full/error).
  // A leak would leave below the wall tops (z < 0) over a floor, between the reservoir's left
  // wall and the bed's right one; the first settle, in a closed reservoir, loses none.
  EXPECT_EQ(a.lost_particles.size(), a.particles_lost);
  EXPECT_LE(a.particles_lost, a.particles_total / 100);
  const double reservoir_wall_left = -(spec.wall_thickness + spec.reservoir_length + spec.blade_thickness);
  for (const auto& q : a.lost_particles)
    EXPECT_TRUE(q.position.z() > 0.0 || q.position.x() < reservoir_wall_left)
        << "particle " << q.id << " left at (" << q.position.transpose() << ") m, t = " << q.time << " s";
  for (const auto& w : a.warnings) EXPECT_NE(w.rfind("dose:", 0), 0u) << w;  // the reservoir holds the dose
  // Every stage ran to completion, in order.
  std::vector<std::string> finished;
  for (const auto& st : seen)
    if (st.fraction == 1.0 && (finished.empty() || finished.back() != st.name)) finished.push_back(st.name);
  EXPECT_EQ(finished, (std::vector<std::string>{"settle", "dose", "settle_dose", "spread", "settle_layer"}));
  EXPECT_TRUE(std::is_sorted(seen.begin(), seen.end(), [](auto& x, auto& y) { return x.index < y.index; }));
  // The overall fraction ends at 1 and rises through the spread, whose length is known.
  EXPECT_DOUBLE_EQ(seen.back().overall, 1.0);
  std::vector<double> spread;
  for (const auto& st : seen)
    if (st.name == "spread") spread.push_back(st.overall);
  ASSERT_GT(spread.size(), 10u);
  EXPECT_TRUE(std::is_sorted(spread.begin(), spread.end()));
  EXPECT_GT(spread.back() - spread.front(), 0.3);  // the spread is most of the run's steps

  // The process stages' deepest overlap is named: its stage, and a wall of the scene or a particle.
  const ProcessOverlapPeak& pk = a.process_overlap_peak;
  EXPECT_GT(pk.relative, 0.0);
  EXPECT_LE(pk.relative, a.peak_overlap);
  EXPECT_NE(std::find(finished.begin() + 1, finished.end(), pk.stage), finished.end()) << pk.stage;
  EXPECT_GT(pk.time, 0.0);
  EXPECT_LE(pk.time, a.simulated_time);
  if (pk.partner_id < 0) {
    EXPECT_TRUE(std::any_of(a.final_walls.begin(), a.final_walls.end(), [&](const Wall& w) { return w.name == pk.wall; }))
        << pk.wall;
  } else {
    EXPECT_TRUE(pk.wall.empty());
    EXPECT_LT(static_cast<std::size_t>(pk.partner_id), a.particles_total);
  }

  // The same spec again gives identical metrics.
  const RecoatingResult b = run_recoating(spec);
  EXPECT_EQ(b.process_overlap_peak.relative, pk.relative);
  EXPECT_EQ(b.process_overlap_peak.stage, pk.stage);
  EXPECT_EQ(b.metrics.packing_fraction.value, m.packing_fraction.value);
  EXPECT_EQ(b.metrics.surface_profile.value, m.surface_profile.value);
  EXPECT_EQ(b.particles_overflow, a.particles_overflow);
}

// Too few particles for the automatic dose (1.5 layers' volume): the piston rises past the bed
// edges and the run says so (the blade then sweeps the whole reservoir).
TEST(Recoating, DoseBeyondThePowderIsReported) {
  RecoatingSpec spec = small_bed();
  spec.particles = 400;
  spec.blade_speed = 0.1;  // a short spread: only the dose matters here
  const RecoatingResult r = run_recoating(spec);
  const auto it = std::find_if(r.warnings.begin(), r.warnings.end(), [](const std::string& w) { return w.rfind("dose:", 0) == 0; });
  ASSERT_NE(it, r.warnings.end());
  EXPECT_NE(it->find("above the bed edges"), std::string::npos) << *it;
}

// The heap the blade pushes climbs its face; at ten times the paper's speed it rose past a 0.1 mm
// ceiling above the blade and 6 % of a 42,000-particle reservoir left the domain. The headroom is
// twice the height a particle thrown at the blade's speed rises, and at least the 0.1 mm the
// paper's speed always had.
TEST(Recoating, HeadroomAboveTheBladeGrowsWithItsSpeed) {
  RecoatingSpec s = small_bed();
  const double volume = 1e-12;
  const process::Layout slow = process::Layout::of(s, volume);
  const double top = std::max(slow.grid_top, s.blade_gap + s.blade_height);
  EXPECT_EQ(slow.z_max, top + 1e-4);  // 10 mm/s: as before
  s.blade_speed = 0.1;
  const process::Layout fast = process::Layout::of(s, volume);
  EXPECT_NEAR(fast.z_max - top, 2 * 0.1 * 0.1 / (2 * 9.81), 1e-12);
  EXPECT_EQ(fast.grid_top, slow.grid_top);  // nothing else moves
  EXPECT_EQ(fast.z_min, slow.z_min);
}

TEST(Recoating, LostPowderIsReportedWithTheFaceItLeftThrough) {
  RecoatingSpec s = small_bed();  // 1,300 particles: 0.1 % is 2 lost, but it takes 3
  const process::Layout l = process::Layout::of(s, 1e-12);
  auto at = [](double x, double z) {
    RemovedParticle r;
    r.position = Vec3(x, 1e-4, z);
    return r;
  };
  EXPECT_EQ(process::lost_warning(s, l, {}), "");
  EXPECT_EQ(process::lost_warning(s, l, {at(0.5e-3, l.z_max + 1e-6)}), "");  // one: the known squeeze
  const std::string w = process::lost_warning(
      s, l, {at(0.5e-3, l.z_max + 1e-6), at(-0.5e-3, l.z_max), at(0.2e-3, l.z_min - 1e-6), at(l.x_min - 1e-6, 0.0)});
  EXPECT_EQ(w.rfind("lost: 4 particles (", 0), 0u) << w;
  EXPECT_NE(w.find("2 through its top"), std::string::npos) << w;
  EXPECT_NE(w.find("1 through its floor, 1 through its left end, 0 elsewhere"), std::string::npos) << w;
  EXPECT_NE(w.find("raise blade.height"), std::string::npos) << w;
  EXPECT_EQ(process::lost_warning(s, l, {at(0.2e-3, l.z_min - 1e-6), at(0.3e-3, l.z_min - 1e-6)}), "");  // two: still the squeeze
  const std::string floor_only =
      process::lost_warning(s, l, {at(0.2e-3, l.z_min - 1e-6), at(0.3e-3, l.z_min - 1e-6), at(0.4e-3, l.z_min - 1e-6)});
  EXPECT_EQ(floor_only.rfind("lost: 3 particles (", 0), 0u) << floor_only;
  EXPECT_NE(floor_only.find("0 through its top"), std::string::npos) << floor_only;
  EXPECT_EQ(floor_only.find("blade.height"), std::string::npos) << floor_only;
}

// End to end at ten times the paper's speed, with a blade low enough (0.2 mm) that the powder
// thrown over it rises past a 0.1 mm ceiling (it lost 261 of the 1,300 particles there, 20 %):
// the powder stays in the domain.
TEST(Recoating, TenTimesTheBladeSpeedKeepsThePowder) {
  RecoatingSpec s = small_bed();
  s.blade_speed = 0.1;
  s.blade_height = 200e-6;
  const RecoatingResult r = run_recoating(s);
  const process::Layout l = process::Layout::of(s, 1e-12);
  std::size_t through_top = 0;
  for (const auto& q : r.lost_particles) through_top += q.position.z() >= l.z_max;
  EXPECT_EQ(through_top, 0u) << r.particles_lost << " lost";
  EXPECT_LE(r.particles_lost, 2u);
  for (const auto& w : r.warnings) EXPECT_NE(w.rfind("lost:", 0), 0u) << w;
}

// The automatic dose lifts the settled powder's top to the bed edges (z = 0) and then by
// dose_layers layer volumes spread over the reservoir; a dose of its own is taken as it is.
TEST(Recoating, TheAutomaticDoseIsDoseLayersLayerVolumes) {
  RecoatingSpec s = small_bed();
  const double top = -50e-6, layer = s.nominal_thickness * s.bed_length / s.reservoir_length;
  EXPECT_DOUBLE_EQ(process::dose(s, top), 50e-6 + 1.5 * layer);
  s.dose_layers = 3.0;
  EXPECT_DOUBLE_EQ(process::dose(s, top), 50e-6 + 3.0 * layer);
  s.dose = 1e-4;
  EXPECT_DOUBLE_EQ(process::dose(s, top), 1e-4);
  s.dose_layers = 0.0;
  const auto errors = validate(s);
  ASSERT_EQ(errors.size(), 1u);
  EXPECT_EQ(errors[0].field, "process.dose_layers");
}

TEST(Recoating, BadSpecNamesEachField) {
  RecoatingSpec s = small_bed();
  s.bed_length = -1;
  s.blade_speed = 0;
  s.particles = 0;
  const auto errors = validate(s);
  std::vector<std::string> fields;
  for (const auto& e : errors) fields.push_back(e.field);
  for (const char* f : {"bed.length", "blade.speed", "powder.particles"})  // JSON paths
    EXPECT_NE(std::find(fields.begin(), fields.end(), f), fields.end()) << f;
  EXPECT_THROW(run_recoating(s), InvalidScene);
}

TEST(Recoating, MetricsThatCannotTileTheWindowAreRefusedBeforeTheRun) {
  auto fields_of = [](const RecoatingSpec& s) {
    std::vector<std::string> f;
    for (const auto& e : validate(s)) f.push_back(e.field);
    return f;
  };
  RecoatingSpec s = small_bed();
  ASSERT_TRUE(validate(s).empty());
  s.metrics.bin_size = 0.7 * s.bed_width;  // no whole number of bins across the bed's width
  EXPECT_EQ(fields_of(s), std::vector<std::string>{"metrics.bin_size"});
  s = small_bed();
  s.metrics.profile_cell = s.metrics.ray_spacing / 2;  // divides the window, but holds no ray
  EXPECT_EQ(fields_of(s), std::vector<std::string>{"metrics.profile_cell"});
  s = small_bed();
  s.metrics.profile_cell = 50e-6;
  s.metrics.ray_spacing = 20e-6;  // 2.5 rays per 50 um cell: allowed (each ray in its centre's cell)
  EXPECT_TRUE(validate(s).empty());
  s = small_bed();
  s.window_x0 = 0.1 * s.bed_length;
  s.window_x1 = 1.5 * s.bed_length;
  EXPECT_EQ(fields_of(s), std::vector<std::string>{"metrics.window.x1"});
}

TEST(Recoating, CancelStopsPromptly) {
  int calls = 0;
  EXPECT_THROW(run_recoating(small_bed(), [&](const RecoatingStage&) { return ++calls < 3; }), Cancelled);
  EXPECT_EQ(calls, 3);
}

// The plan is what the server's cost limits hold a job to: its step must be the step the run
// uses, and its bounds must hold even when no settle ever settles.
TEST(Recoating, PlanBoundsARunWhoseSettlesAllReachTheirLimit) {
  RecoatingSpec spec = small_bed();
  spec.particles = 300;
  spec.settle_speed = 1e-12;  // never reached: every settle runs to max_settle_time
  spec.max_settle_time = 4e-3;
  spec.blade_speed = 0.1;
  const RunPlan plan = plan_recoating(spec);
  const RecoatingResult r = run_recoating(spec);
  EXPECT_EQ(r.time_step, plan.time_step);
  const auto unsettled = std::count_if(r.warnings.begin(), r.warnings.end(), [](const std::string& w) {
    return w.find("not settled after max_settle_time") != std::string::npos;
  });
  EXPECT_EQ(unsettled, 3);
  EXPECT_GE(double(r.steps), 3 * std::floor(spec.max_settle_time / plan.time_step));
  EXPECT_LE(double(r.steps), plan.max_steps);
  EXPECT_LE(r.simulated_time, plan.max_simulated_time);
  // A bound, not a guess ten times over.
  EXPECT_GT(double(r.steps), 0.3 * plan.max_steps) << r.steps << " of " << plan.max_steps;
}

TEST(Recoating, PlanRefusesWhatTheRunWouldRefuse) {
  RecoatingSpec s = small_bed();
  s.blade_speed = 0;
  EXPECT_THROW(plan_recoating(s), InvalidScene);
  s = small_bed();
  s.options.time_step = 1e-9;  // the step a spec asks for is the step planned
  EXPECT_EQ(plan_recoating(s).time_step, 1e-9);
}

TEST(Recoating, StiffnessScalesWithSurfaceEnergy) {
  EXPECT_DOUBLE_EQ(paper_stiffness(0.0), 0.05);
  EXPECT_DOUBLE_EQ(paper_stiffness(1e-4), 0.05);
  EXPECT_DOUBLE_EQ(paper_stiffness(4e-4), 0.2);  // the paper's 4 gamma_0 case
}

}  // namespace
}  // namespace recoat
