// The settled-bed cache (recoating.hpp): which spec fields the key holds, and that a run that
// reuses a bed equals a run that settles it itself, bit for bit.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <variant>

#include "recoat/recoating.hpp"
#include "beds.hpp"

namespace recoat {
namespace {
using test::tiny_bed;


class MemoryStore : public SettledBedStore {
 public:
  std::optional<SettledBed> load(const std::string& key) override {
    ++loads;
    auto it = beds.find(key);
    if (it == beds.end()) return std::nullopt;
    return it->second;
  }
  void save(const std::string& key, const SettledBed& bed) override { beds[key] = bed, ++saves; }
  std::map<std::string, SettledBed> beds;
  int loads = 0, saves = 0;
};

TEST(SettledBed, KeyHoldsWhatTheFirstSettleDependsOnAndNothingElse) {
  const RecoatingSpec base = tiny_bed();
  const std::string k = settling_key(base);
  auto key_with = [&](auto change) {
    RecoatingSpec s = base;
    change(s);
    return settling_key(s);
  };
  // After the first settle only: the same bed.
  EXPECT_EQ(k, key_with([](RecoatingSpec& s) { s.blade_speed = 0.05; }));
  EXPECT_EQ(k, key_with([](RecoatingSpec& s) { s.nominal_thickness = 150e-6; }));
  EXPECT_EQ(k, key_with([](RecoatingSpec& s) { s.dose = 1e-4; }));
  EXPECT_EQ(k, key_with([](RecoatingSpec& s) { s.bed_length = 1e-3; }));
  EXPECT_EQ(k, key_with([](RecoatingSpec& s) { s.blade_gap = 20e-6; }));
  EXPECT_EQ(k, key_with([](RecoatingSpec& s) { s.particle_blade = ContactLaw{}; }));
  // The settle itself: another bed.
  EXPECT_NE(k, key_with([](RecoatingSpec& s) { s.seed = 2; }));
  EXPECT_NE(k, key_with([](RecoatingSpec& s) { s.particles = 501; }));
  EXPECT_NE(k, key_with([](RecoatingSpec& s) { s.particle_particle.adhesion.surface_energy = 2e-4; }));
  EXPECT_NE(k, key_with([](RecoatingSpec& s) { s.particle_particle.tangential.friction = 0.3; }));
  EXPECT_NE(k, key_with([](RecoatingSpec& s) { s.particle_substrate = ContactLaw{}; }));
  EXPECT_NE(k, key_with([](RecoatingSpec& s) { s.reservoir_length = 0.7e-3; }));
  EXPECT_NE(k, key_with([](RecoatingSpec& s) { s.size_distribution.median_diameter = 30e-6; }));
  EXPECT_NE(k, key_with([](RecoatingSpec& s) { s.options.time_step_factor = 0.1; }));
  EXPECT_NE(k, key_with([](RecoatingSpec& s) { s.options.threads = 2; }));
  EXPECT_NE(k, key_with([](RecoatingSpec& s) { s.settle_speed = 1e-3; }));
}

// The settled bed is where the whole scene starts: no particle may touch a wall there that it
// did not touch in the reservoir's scene (the reservoir's faces and the piston top), or the
// first step of the whole scene meets a runaway overlap. With rolling resistance and 4 gamma_0
// a particle used to stay on a reservoir-wall top that the whole scene makes the blade's place
// (surface-energy-4x with rolling friction 0.1 stopped at step 0, issue 17).
TEST(SettledBed, EverySettledBedIsAValidStartOfTheWholeScene) {
  for (bool rolling : {false, true}) {
    RecoatingSpec spec = tiny_bed();
    spec.particles = 800;  // a grid taller than the reservoir's walls: powder above their tops
    if (rolling) {
      spec.particle_particle.adhesion.surface_energy = 4e-4;
      spec.particle_particle.normal.stiffness = paper_stiffness(4e-4);
      spec.particle_particle.rolling.law = RollingLaw::spring;
      spec.particle_particle.rolling.friction = 0.1;
    }
    MemoryStore store;
    // Cancel as the dose starts: the bed is saved by then.
    EXPECT_THROW(run_recoating(spec, [](const RecoatingStage& st) { return st.index == 0; }, &store), Cancelled);
    ASSERT_EQ(store.beds.size(), 1u);
    const SettledBed& bed = store.beds.begin()->second;
    EXPECT_EQ(bed.particles.size(), bed.particles_placed) << "the closed reservoir loses nothing";
    const Scene whole = recoating_scene(spec);
    const double xr1 = -spec.wall_thickness, xr0 = xr1 - spec.reservoir_length;
    const double piston_top = std::get<Box>(whole.walls[0].shape).hi.z();
    double grid_top = 0;
    for (const auto& p : whole.particles) grid_top = std::max(grid_top, p.position.z() + p.radius);
    ASSERT_GT(grid_top, 0.0) << "the test needs powder above the wall tops at the start";
    for (std::size_t i = 0; i < bed.particles.size(); ++i) {
      const Vec3 c = bed.particles.position[i];
      const double r = bed.particles.radius[i];
      const double in_reservoir = std::max({0.0, r - (c.x() - xr0), r - (xr1 - c.x()), r - (c.z() - piston_top)});
      EXPECT_LT(in_reservoir, 0.1 * r) << "particle " << i;
      for (const Wall& w : whole.walls) {
        const Box& b = std::get<Box>(w.shape);
        const Vec3 q = c.cwiseMax(b.lo).cwiseMin(b.hi);
        const double overlap = (c - q).norm() == 0 ? 2 * r : std::max(0.0, r - (c - q).norm());
        EXPECT_LE(overlap, in_reservoir + 1e-12 * r)
            << (rolling ? "rolling: " : "") << "particle " << i << " at (" << c.transpose() << ") in " << w.name;
      }
    }
  }
}

TEST(SettledBed, ReusedBedGivesTheRunThatSettlesItself) {
  MemoryStore store;
  RecoatingSpec first = tiny_bed();
  const RecoatingResult a = run_recoating(first, {}, &store);
  EXPECT_FALSE(a.settled_bed_reused);
  ASSERT_EQ(store.saves, 1);

  RecoatingSpec other = tiny_bed();  // another blade speed: the same reservoir
  other.blade_speed = 0.02;
  std::vector<RecoatingStage> seen;
  const RecoatingResult b = run_recoating(other, [&](const RecoatingStage& st) {
    seen.push_back(st);
    return true;
  }, &store);
  EXPECT_TRUE(b.settled_bed_reused);
  EXPECT_EQ(store.saves, 1);
  ASSERT_FALSE(seen.empty());
  EXPECT_EQ(seen.front().name, "settle");  // reported as done at once
  EXPECT_EQ(seen.front().fraction, 1.0);

  const RecoatingResult c = run_recoating(other);  // no store: settles itself
  EXPECT_FALSE(c.settled_bed_reused);
  EXPECT_EQ(b.steps, c.steps);
  EXPECT_EQ(b.simulated_time, c.simulated_time);
  EXPECT_EQ(b.reservoir_packing_fraction, c.reservoir_packing_fraction);
  EXPECT_EQ(b.metrics.packing_fraction.value, c.metrics.packing_fraction.value);
  EXPECT_EQ(b.metrics.surface_profile.value, c.metrics.surface_profile.value);
  EXPECT_EQ(b.particles_overflow, c.particles_overflow);
  ASSERT_EQ(b.snapshots.size(), c.snapshots.size());
  EXPECT_EQ(b.snapshots[0].particles.position, c.snapshots[0].particles.position);
  // The blade speed mattered after the settle: the two speeds' runs differ.
  EXPECT_NE(a.metrics.packing_fraction.value, b.metrics.packing_fraction.value);
  EXPECT_EQ(a.reservoir_packing_fraction, b.reservoir_packing_fraction);
}

TEST(SettledBed, ABedOfAnotherParticleCountIsNotUsed) {
  MemoryStore store;
  RecoatingSpec s = tiny_bed();
  SettledBed wrong;
  wrong.particles_placed = 3;  // as if a foreign entry sat under this key
  store.beds[settling_key(s)] = wrong;
  const RecoatingResult r = run_recoating(s, {}, &store);
  EXPECT_FALSE(r.settled_bed_reused);
  EXPECT_EQ(r.particles_total, 500u);
  EXPECT_EQ(store.beds[settling_key(s)].particles_placed, 500u);  // replaced by the computed bed
}

}  // namespace
}  // namespace recoat
