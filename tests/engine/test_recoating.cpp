// The recoating process end to end on a bed small enough for CI (1 x 0.3 mm, t0 = 100 um), with
// the paper's reference powder (gamma_0) and blade speed (10 mm/s).
#include <gtest/gtest.h>

#include <algorithm>

#include "recoat/recoating.hpp"

namespace recoat {
namespace {

RecoatingSpec small_bed() {
  RecoatingSpec s;
  s.bed_length = 1e-3;
  s.reservoir_length = 1e-3;
  s.bed_width = 0.3e-3;
  s.nominal_thickness = 100e-6;
  s.overflow_length = 0.5e-3;
  s.particles = 1300;
  s.window_x0 = 0.2e-3;
  s.window_x1 = 0.8e-3;
  return s;
}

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
  // This realization loses none. A change of rounding anywhere gives another realization, which
  // may lose one: with the adhesion force summed in another order, one particle left the domain
  // backwards over the reservoir at 0.1 m/s, the signature of a particle squeezed under the blade
  // on a wall top and thrown out (ARCHITECTURE.md, "Where losses come from").
  EXPECT_EQ(a.particles_lost, 0u);
  EXPECT_EQ(a.particles_total, 1300u);
  EXPECT_GT(a.particles_in_layer, 100u);
  EXPECT_EQ(a.final_particles.size() + a.particles_overflow, a.particles_total);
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

  // The same spec again gives identical metrics.
  const RecoatingResult b = run_recoating(spec);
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

TEST(Recoating, BadSpecNamesEachField) {
  RecoatingSpec s = small_bed();
  s.bed_length = -1;
  s.blade_speed = 0;
  s.particles = 0;
  const auto errors = validate(s);
  std::vector<std::string> fields;
  for (const auto& e : errors) fields.push_back(e.field);
  for (const char* f : {"bed_length", "blade_speed", "particles"})
    EXPECT_NE(std::find(fields.begin(), fields.end(), f), fields.end()) << f;
  EXPECT_THROW(run_recoating(s), InvalidScene);
}

TEST(Recoating, CancelStopsPromptly) {
  int calls = 0;
  EXPECT_THROW(run_recoating(small_bed(), [&](const RecoatingStage&) { return ++calls < 3; }), Cancelled);
  EXPECT_EQ(calls, 3);
}

TEST(Recoating, StiffnessScalesWithSurfaceEnergy) {
  EXPECT_DOUBLE_EQ(paper_stiffness(0.0), 0.05);
  EXPECT_DOUBLE_EQ(paper_stiffness(1e-4), 0.05);
  EXPECT_DOUBLE_EQ(paper_stiffness(4e-4), 0.2);  // the paper's 4 gamma_0 case
}

}  // namespace
}  // namespace recoat
