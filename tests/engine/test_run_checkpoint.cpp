// A recoating run continued from any of its checkpoints ends bit for bit where the run that was
// never interrupted ends; keeping checkpoints changes nothing; and a checkpoint that does not
// fit is set aside with a warning, the run starting over.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "recoat/recoating.hpp"
#include "beds.hpp"

namespace recoat {
namespace {
using test::tiny_bed;


// Keeps every checkpoint (interval 0: at every safe point), labelled with the stage it was
// taken in; hands out `next` when asked.
struct MemoryStore : CheckpointStore {
  std::vector<std::pair<std::string, std::string>> saved;  // (stage, bytes)
  std::string stage;
  std::optional<std::string> next;
  std::optional<std::string> load() override { return next; }
  void save(const std::string& state) override { saved.emplace_back(stage, state); }
  double interval() const override { return 0.0; }
};

void expect_same_result(const RecoatingResult& a, const RecoatingResult& b) {
  ASSERT_EQ(a.final_particles.size(), b.final_particles.size());
  for (std::size_t i = 0; i < a.final_particles.size(); ++i) {
    EXPECT_EQ(a.final_particles.id[i], b.final_particles.id[i]);
    EXPECT_EQ(a.final_particles.position[i], b.final_particles.position[i]) << "particle " << a.final_particles.id[i];
    EXPECT_EQ(a.final_particles.velocity[i], b.final_particles.velocity[i]);
  }
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.simulated_time, b.simulated_time);
  EXPECT_EQ(a.metrics.packing_fraction.mean(), b.metrics.packing_fraction.mean());
  EXPECT_EQ(a.metrics.layer_height, b.metrics.layer_height);
  EXPECT_EQ(a.metrics.layer_height_std, b.metrics.layer_height_std);
  EXPECT_EQ(a.particles_overflow, b.particles_overflow);
  EXPECT_EQ(a.particles_lost, b.particles_lost);
  EXPECT_EQ(a.peak_overlap, b.peak_overlap);
  EXPECT_EQ(a.reservoir_packing_fraction, b.reservoir_packing_fraction);
  ASSERT_EQ(a.snapshots.size(), b.snapshots.size());
  for (std::size_t k = 0; k < a.snapshots.size(); ++k) {
    EXPECT_EQ(a.snapshots[k].stage, b.snapshots[k].stage);
    EXPECT_EQ(a.snapshots[k].time, b.snapshots[k].time);
    EXPECT_EQ(a.snapshots[k].particles.position, b.snapshots[k].particles.position) << a.snapshots[k].stage;
  }
  ASSERT_EQ(a.stage_timings.size(), b.stage_timings.size());
  for (std::size_t k = 0; k < a.stage_timings.size(); ++k) EXPECT_EQ(a.stage_timings[k].steps, b.stage_timings[k].steps);
}

// The run never interrupted, computed once for both tests.
const RecoatingResult& plain_run() {
  static const RecoatingResult r = run_recoating(tiny_bed());
  return r;
}

TEST(RunCheckpoint, ResumedFromAnyStageEndsBitwiseWhereTheStraightRunEnds) {
  const RecoatingSpec spec = tiny_bed();
  const RecoatingResult& plain = plain_run();

  MemoryStore store;
  const RecoatingResult kept = run_recoating(spec, [&](const RecoatingStage& s) {
    store.stage = s.name;
    return true;
  }, nullptr, &store);
  expect_same_result(plain, kept);  // keeping checkpoints changes nothing
  EXPECT_EQ(kept.resumed_at_step, 0u);

  // One checkpoint from the middle of each process stage.
  std::map<std::string, std::vector<const std::string*>> by_stage;
  for (const auto& [stage, bytes] : store.saved) by_stage[stage].push_back(&bytes);
  for (const char* stage : {"dose", "settle_dose", "spread", "settle_layer"}) {
    ASSERT_FALSE(by_stage[stage].empty()) << "no checkpoint in " << stage;
    MemoryStore from;
    from.next = *by_stage[stage][by_stage[stage].size() / 2];
    const RecoatingResult resumed = run_recoating(spec, {}, nullptr, &from);
    SCOPED_TRACE(stage);
    EXPECT_GT(resumed.resumed_at_step, 0u);
    EXPECT_LE(resumed.resumed_at_step, plain.steps);
    EXPECT_EQ(resumed.warnings, plain.warnings);
    expect_same_result(plain, resumed);
  }
  EXPECT_TRUE(by_stage["settle"].empty()) << "the first settle runs in its own scene: no checkpoints there";

  // Cancelled mid-spread (as a stopping server cancels its runs), with no periodic checkpoint
  // due: the run keeps one where it stopped, and the next run goes on from there.
  struct SlowStore : MemoryStore {
    double interval() const override { return 1e9; }
  } stopped;
  int spread_reports = 0;
  EXPECT_THROW(run_recoating(spec, [&](const RecoatingStage& s) { return s.name != "spread" || ++spread_reports < 20; },
                             nullptr, &stopped),
               Cancelled);
  ASSERT_EQ(stopped.saved.size(), 1u);
  MemoryStore from;
  from.next = stopped.saved.front().second;
  const RecoatingResult resumed = run_recoating(spec, {}, nullptr, &from);
  EXPECT_GT(resumed.resumed_at_step, 0u);
  expect_same_result(plain, resumed);
}

TEST(RunCheckpoint, ACheckpointThatDoesNotFitIsSetAsideAndTheRunStartsOver) {
  const RecoatingSpec spec = tiny_bed();
  const RecoatingResult& plain = plain_run();
  MemoryStore damaged;
  damaged.next = std::string("recrun1 but not really");
  const RecoatingResult a = run_recoating(spec, {}, nullptr, &damaged);
  EXPECT_EQ(a.resumed_at_step, 0u);
  ASSERT_FALSE(a.warnings.empty());
  EXPECT_NE(a.warnings.front().find("checkpoint not used"), std::string::npos) << a.warnings.front();
  expect_same_result(plain, a);

  // Another spec's checkpoint (more particles; its run stopped after its first): refused the
  // same way.
  RecoatingSpec other = spec;
  other.particles = 600;
  MemoryStore from_other;
  EXPECT_THROW(run_recoating(other, [&](const RecoatingStage&) { return from_other.saved.empty(); }, nullptr, &from_other),
               Cancelled);
  ASSERT_FALSE(from_other.saved.empty());
  MemoryStore foreign;
  foreign.next = from_other.saved.back().second;
  const RecoatingResult b = run_recoating(spec, {}, nullptr, &foreign);
  EXPECT_EQ(b.resumed_at_step, 0u);
  expect_same_result(plain, b);
}

TEST(RunCheckpoint, ACheckpointThatCannotBeWrittenCostsOnlyTheCheckpoint) {
  struct FullDisk : MemoryStore {
    void save(const std::string&) override { throw std::runtime_error("no space left on device"); }
  } full;
  const RecoatingResult r = run_recoating(tiny_bed(), {}, nullptr, &full);
  const auto said = std::count_if(r.warnings.begin(), r.warnings.end(), [](const std::string& w) {
    return w.find("a checkpoint could not be written (no space left on device)") != std::string::npos;
  });
  EXPECT_EQ(said, 1) << "said once, however many checkpoints failed";
  expect_same_result(plain_run(), r);
}

}  // namespace
}  // namespace recoat
