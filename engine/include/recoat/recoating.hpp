#pragma once
// The recoating process of the seed paper (section 3; docs/model.md section 12) built from engine
// pieces: particles of sampled sizes on a grid above the reservoir piston settle under gravity;
// the piston rises by a dose; a rigid rectangular blade crosses the bed at constant speed; the
// layer settles; the layer metrics are measured in the central window.
//
// Geometry (x is the recoating direction, z the build-platform normal, y periodic):
//
//   blade ->  |##|                                                    z = blade_gap (lower edge)
//   ---------+  +-------------------------------------------+  +---- z = 0: bed wall top edges
//   reservoir|  |            powder bed, floor z = -t0      |  |  overflow pit
//   piston   |  |                                           |  |
//   x: [-reservoir_length - w, -w]  [-w, 0]  [0, bed_length]  [bed_length, bed_length + w]
//
// All lengths in metres, speeds in m/s, times in s.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "recoat/layer_metrics.hpp"
#include "recoat/powder.hpp"
#include "recoat/simulation.hpp"

namespace recoat {

// The paper's reference interaction (seed paper section 2; docs/model.md section 9): k_N = 0.05 N/m,
// e = 0.4, mu = 0.4, gamma_0 = 1e-4 J/m^2, A = 40e-20 J, c_FPO = 0.01, tension cut-off on, and
// the spring rolling law with mu_R = 0.1: the papers' rolling law and coefficient are unknown
// (docs/model.md Q1), and of the laws the study tried this one fits the paper's numbers best.
ContactLaw paper_reference_law();

// SimulationOptions as the recoating process defaults them: the engine's, with sleeping on.
inline SimulationOptions recoating_options() {
  SimulationOptions o;
  o.sleep.enabled = true;
  return o;
}

struct RecoatingSpec {
  // Powder
  SizeDistribution size_distribution;  // docs/model.md section 9, fit A
  std::uint64_t seed = 1;              // size-distribution and placement seed
  Material material;                   // Ti-6Al-4V, 4430 kg/m^3
  std::size_t particles = 21000;       // particles placed in the reservoir
  // Interaction classes (docs/model.md sections 3-6, 8); unset wall classes copy particle_particle.
  ContactLaw particle_particle = paper_reference_law();
  std::optional<ContactLaw> particle_substrate;  // bed floor and walls, reservoir walls and piston
  std::optional<ContactLaw> particle_blade;
  // Geometry
  double bed_length = 5e-3;
  double bed_width = 1e-3;            // the periodic y extent
  double nominal_thickness = 150e-6;  // t0 = 3 d_max,0
  double blade_gap = 10e-6;           // d_min / 2 above the bed wall edges
  double reservoir_length = 5e-3;
  double wall_thickness = 100e-6;     // the bed walls between reservoir, bed and overflow
  // The paper does not give it; 50 um brings the study's layers nearer the paper's numbers than
  // 0.2 mm did, chosen with the rolling law (docs/model.md 14.1).
  double blade_thickness = 50e-6;
  double blade_height = 1e-3;
  double overflow_length = 1e-3;
  // Process
  double dose = 0.0;         // piston rise [m]; 0: automatic, by dose_layers
  // The automatic dose: the piston lifts the settled powder's top to the bed edges and then by
  // this many layer volumes (t0 x bed length). The paper states only "a defined amount".
  double dose_layers = 1.5;
  double piston_speed = 5e-3;
  double blade_speed = 10e-3;  // V_B
  double blade_travel_past_bed = 0.5e-3;  // blade stops this far beyond the right bed wall
  // Settling ends when the root-mean-square particle speed is below settle_speed, or after
  // max_settle_time (then flagged in the result).
  double settle_speed = 2e-3;
  double max_settle_time = 0.2;
  // Measurement window along x, from the bed's left edge (x = 0); window_x1 <= window_x0
  // selects the central 60 % of the bed (1..4 mm of 5 mm). y spans the bed width. metrics gives
  // the resolutions; its window, floor (z = -t0) and t0 are set from this spec.
  double window_x0 = 0.0, window_x1 = 0.0;
  LayerMetricsOptions metrics;
  // Sleeping on (the engine's default is off): at rest, most of the reservoir and the spread layer
  // cost nothing until the blade comes near. Six paired runs at the paper's scale showed no bias
  // beyond 0.82 of the seed-to-seed spread on any metric, for 0.74-0.81x the wall time at 42,000
  // particles (two seeds; bench/README.md, issue 16; studies/meier2019/results/sleep.md).
  SimulationOptions options = recoating_options();
  bool stage_snapshots = true;  // keep the particles at the end of every stage (result files)
  double snapshot_interval = 0;  // [s] also keep them every this much simulated time (0: never)
};

struct RecoatingStage {
  std::string name;   // "settle", "dose", "settle_dose", "spread", "settle_layer"
  double fraction;    // 0..1 within the stage
  std::size_t index;  // 0..stage_count-1
  std::size_t count;
  // 0..1 of the whole run by time steps: the dose and spread steps are known in advance, the
  // settles after the first are estimated from it (so this can step when an estimate is off).
  double overall = 0.0;
};
// Return false to cancel (the run then throws Cancelled).
using RecoatingProgress = std::function<bool(const RecoatingStage&)>;

// Where one stage's wall-clock time went (bench/README: the levers of speed).
struct StageTiming {
  std::string stage;
  std::uint64_t steps = 0;
  double wall_time = 0.0;  // [s]
  PhaseTimes phases;       // of this stage; wall_time minus their sum is progress, snapshots, settle checks
  std::uint64_t neighbor_rebuilds = 0;  // pair and wall lists rebuilt in this stage
};

// Where the largest overlap of the process stages (after the first settle) was reached.
struct ProcessOverlapPeak {
  double relative = 0.0;         // delta / min(R_i, R_j)
  std::string stage;             // dose, settle_dose, spread or settle_layer
  double time = 0.0;             // [s] from the run's start
  std::uint64_t particle_id = 0;
  std::int64_t partner_id = -1;  // the other particle's id, or -1: the wall named in `wall`
  std::string wall;              // e.g. "blade", "substrate"
  Vec3 position = Vec3::Zero();  // [m] the particle's centre
};

struct RecoatingResult {
  LayerMetrics metrics;
  double reservoir_packing_fraction = 0.0;  // bulk, after the first settle
  std::size_t particles_total = 0, particles_in_layer = 0, particles_overflow = 0, particles_lost = 0;
  // Where and when the particles lost after the first settle left the domain (time from the
  // run's start). Losses in the first settle are counted in particles_lost only (a bed from
  // the SettledBedStore keeps no record of them).
  std::vector<RemovedParticle> lost_particles;
  std::uint64_t steps = 0;
  double time_step = 0.0, simulated_time = 0.0;
  double peak_overlap = 0.0;  // largest relative overlap of the run
  ProcessOverlapPeak process_overlap_peak;  // the largest after the first settle, and where
  int threads = 0;            // OpenMP threads used
  bool settled_bed_reused = false;  // the first settle came from the SettledBedStore
  // Continued from a checkpoint (CheckpointStore): its step (0: not resumed), and the wall-clock
  // seconds the interrupted attempts had spent up to it.
  std::uint64_t resumed_at_step = 0;
  double wall_time_before_resume = 0.0;
  std::vector<std::string> warnings;  // e.g. a settle stage that hit max_settle_time
  std::vector<StageTiming> stage_timings;  // one per stage run here (a reused settle has none)
  ParticleSnapshot final_particles;
  std::vector<Wall> final_walls;  // where the piston and blade ended
  Domain domain;                  // the whole scene's
  struct Snapshot {
    std::string stage;  // the stage that just ended
    double time = 0.0;  // [s]
    ParticleSnapshot particles;
    std::vector<Wall> walls;  // the whole scene's walls where they stood then
  };
  std::vector<Snapshot> snapshots;  // stage ends, if stage_snapshots
};

// The reservoir after the first settle, which runs in a scene of the reservoir alone (its
// piston and side walls): what a settled-bed cache keeps.
struct SettledBed {
  ParticleSnapshot particles;
  double time = 0.0;          // [s] simulated
  std::uint64_t steps = 0;
  double peak_overlap = 0.0;
  std::size_t particles_placed = 0;   // before the settle (some may have left the domain)
  std::vector<std::string> warnings;  // e.g. not settled after max_settle_time
};

// Where settled beds are kept between runs, by settling_key(). The engine does no I/O: the
// pipeline keeps them in a folder. load returns nothing on a miss (or an unreadable entry).
class SettledBedStore {
 public:
  virtual ~SettledBedStore() = default;
  virtual std::optional<SettledBed> load(const std::string& key) = 0;
  virtual void save(const std::string& key, const SettledBed& bed) = 0;
};

// Canonical text of every spec field the first settle depends on (powder, seed, particle and
// substrate laws, reservoir length and width, wall thickness, settle criteria, numerics): runs
// whose texts are equal settle the same reservoir, whatever their blade, bed, dose or layer.
std::string settling_key(const RecoatingSpec& spec);

// The paper's stiffness for surface energy gamma: 0.05 N/m * max(1, gamma / 1e-4 J/m^2), which
// keeps the adhesive penetration 4 pi gamma / k_N at 2.5 % (docs/model.md section 3).
double paper_stiffness(double surface_energy);

// Lists the spec's invalid fields (empty when valid).
std::vector<FieldError> validate(const RecoatingSpec& spec);
// The scene at the start of the process (particles on their grid above the piston).
Scene recoating_scene(const RecoatingSpec& spec);
// The process's time step and upper bounds of its steps and simulated time: three settles that
// all reach max_settle_time, the largest dose and the blade's whole travel. Validates the spec.
RunPlan plan_recoating(const RecoatingSpec& spec);
// Where one run keeps its checkpoint (the engine does no I/O: the pipeline keeps it in a file
// beside the job). A run given one saves its whole state there every interval() seconds of wall
// clock during the process stages (after the first settle), and a run that finds one there
// continues from it: bit for bit the run that was interrupted, when the thread count is the
// same. load returns nothing when there is none, and throws std::invalid_argument for one it
// knows is not this spec's (the engine checks only the particle count, the walls, the time step
// and the thread count: a store holds one spec's checkpoints); a checkpoint that does not fit is
// not used, with a warning, and the run starts over.
class CheckpointStore {
 public:
  virtual ~CheckpointStore() = default;
  virtual std::optional<std::string> load() = 0;
  virtual void save(const std::string& state) = 0;
  virtual double interval() const = 0;  // [s] of wall clock between checkpoints
};

// Runs the whole process. Throws InvalidScene, UnstableRun or Cancelled. With a store, the
// first settle is loaded from it when present and saved to it when computed; a run is the same
// either way (the process always continues from the settled bed's particle state; contact
// history starts afresh there). With checkpoints, see CheckpointStore.
RecoatingResult run_recoating(const RecoatingSpec& spec, const RecoatingProgress& progress = {},
                              SettledBedStore* store = nullptr, CheckpointStore* checkpoints = nullptr);

}  // namespace recoat
