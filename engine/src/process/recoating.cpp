// The recoating process (seed paper section 3; docs/model.md): its scene, its plan and its run,
// a sequence of stages on the layout of process/layout.hpp. It uses only the public engine API.
#include "recoat/recoating.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <sstream>

#include "process/layout.hpp"
#include "process/stages.hpp"
#include "state_io.hpp"

namespace recoat {
namespace {
using namespace process;

// The stages, in order: settle, dose, settle_dose, spread, settle_layer.
constexpr std::size_t kStages = 5;

struct Prepared {
  Layout layout;
  Scene scene;
};

Prepared prepare(const RecoatingSpec& s) {
  if (auto errors = validate(s); !errors.empty()) throw InvalidScene(std::move(errors));
  const auto radii = sample_radii(s.size_distribution, s.particles, s.seed);
  Prepared p{Layout::of(s, sphere_volume_sum(radii)), Scene{}};
  const Layout& l = p.layout;
  Scene& scene = p.scene;
  scene.domain = process_domain(s, l);
  scene.materials = {s.material};
  scene.interactions = {s.particle_particle, s.particle_substrate.value_or(s.particle_particle),
                        s.particle_blade.value_or(s.particle_particle)};
  scene.walls = process_walls(s, l);
  scene.particles = place_on_grid(radii, Vec3(l.xr0, 0, l.piston_top), Vec3(l.xr1, s.bed_width, l.grid_top), 0.05, 1.0, s.seed);
  return p;
}

void require_all_placed(const Scene& scene, const RecoatingSpec& s) {
  if (scene.particles.size() < s.particles)
    throw InvalidScene({{"powder.particles", std::to_string(s.particles),
                         "<= " + std::to_string(scene.particles.size()) + " (the reservoir grid is full)"}});
}

// The first settle's scene: the reservoir's walls and the whole scene's particles. Only the
// particle and substrate classes occur in it.
Scene reservoir_scene(const RecoatingSpec& s, const Layout& l, std::vector<Particle> particles) {
  Scene scene;
  scene.domain = reservoir_domain(s, l);
  scene.materials = {s.material};
  scene.interactions = {s.particle_particle, s.particle_substrate.value_or(s.particle_particle)};
  scene.walls = reservoir_walls(s, l);
  scene.particles = std::move(particles);
  return scene;
}

std::vector<Particle> particles_of(const ParticleSnapshot& snap) {
  std::vector<Particle> out(snap.size());
  for (std::size_t i = 0; i < snap.size(); ++i) {
    Particle& q = out[i];
    q.position = snap.position[i];
    q.velocity = snap.velocity[i];
    q.angular_velocity = snap.angular_velocity[i];
    q.radius = snap.radius[i];
    q.material = snap.material[i];
    q.id = snap.id[i];
  }
  return out;
}

// Bulk packing of the settled reservoir (the middle half of its height, away from the walls)
// and the powder top (95th percentile of the particle tops).
std::pair<double, double> reservoir_packing(const RecoatingSpec& s, const Layout& l, const ParticleSnapshot& snap) {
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
  return {h > 0 ? v / ((hi - lo).prod()) : 0.0, top};
}

// A piston lifted past the bed edges means the reservoir holds less powder than the dose: the
// blade (walls do not collide) then sweeps the whole reservoir, a different process.
void warn_short_reservoir(const RecoatingSpec& s, const Layout& l, double rise, std::vector<std::string>& warnings) {
  const double piston_above_edges = l.piston_top + rise;
  if (piston_above_edges <= 0) return;
  std::ostringstream w;
  w << "dose: the piston top rises " << 1e6 * piston_above_edges << " um above the bed edges (blade gap "
    << 1e6 * s.blade_gap
    << " um): the reservoir holds less powder than the dose, the blade sweeps all of it; add particles or lower process.dose";
  warnings.push_back(w.str());
}

// The layer metrics of the particles in the bed, floor at z = -t0.
void measure(const RecoatingSpec& s, const ParticleSnapshot& snap, RecoatingResult& out) {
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
    if (x.x() >= 0 && x.x() <= s.bed_length && x.z() >= -s.nominal_thickness &&
        x.z() <= s.blade_gap + s.size_distribution.max_diameter) {
      layer_x.push_back(x);
      layer_r.push_back(snap.radius[i]);
    }
  }
  out.particles_in_layer = layer_x.size();
  out.metrics = measure_layer(layer_x, layer_r, m);
}

// One run: the stages on the reservoir's simulation, then on the whole scene's.
class RecoatingRun {
 public:
  RecoatingRun(const RecoatingSpec& s, const RecoatingProgress& progress, SettledBedStore* store,
               CheckpointStore* checkpoints)
      : s_(s), prepared_(prepare(s)), l_(prepared_.layout), parked_walls_(prepared_.scene.walls),
        // Timed snapshots inside the first settle exist only where it is computed: no cache then.
        store_(s.snapshot_interval > 0 ? nullptr : store), checkpoints_(checkpoints),
        stages_(expected_steps(), progress, {s.stage_snapshots, s.snapshot_interval}) {
    require_all_placed(prepared_.scene, s);
    out_.particles_total = prepared_.scene.particles.size();
    out_.domain = prepared_.scene.domain;
  }

  RecoatingResult run() {
    if (!resume()) {
      const SettledBed bed = first_settle();
      bed_peak_overlap_ = bed.peak_overlap;
      out_.peak_overlap = bed.peak_overlap;
      out_.particles_lost = out_.particles_total - bed.particles.size();  // left the reservoir's domain
      const auto [packing, top] = reservoir_packing(s_, l_, bed.particles);
      out_.reservoir_packing_fraction = packing;
      rise_ = std::max(dose(s_, top), 0.0);
      warn_short_reservoir(s_, l_, rise_, stages_.warnings);
    }
    // A checkpoint that cannot be written (a full disk) costs only the checkpoint: the run goes
    // on, and says so once.
    if (checkpoints_)
      stages_.checkpoint_every(checkpoints_->interval(), [this] {
        try {
          save_checkpoint();
        } catch (const std::exception& e) {
          if (!checkpoint_failed_)
            stages_.warnings.push_back(std::string("a checkpoint could not be written (") + e.what() +
                                       "); the run went on without");
          checkpoint_failed_ = true;
        }
      });
    try {
      for (std::size_t k = stages_.stage(); k < kStages; ++k) process_stage(k);
    } catch (const Cancelled&) {
      // A server stopping cancels its runs: keep where this one was, so that nothing is lost.
      if (checkpoints_) try {
          save_checkpoint();
        } catch (const std::exception&) {  // (the last periodic checkpoint stays)
        }
      throw;
    }
    return finish();
  }

 private:
  // The stages after the first settle (index 1..4), on the whole scene's simulation.
  void process_stage(std::size_t k) {
    const double density = s_.material.density;
    if (k == 1) stages_.move_wall("dose", kPiston, Vec3(0, 0, s_.piston_speed), rise_);
    if (k == 2) stages_.settle("settle_dose", s_.settle_speed, s_.max_settle_time, density);
    if (k == 3) stages_.move_wall("spread", kBlade, Vec3(s_.blade_speed, 0, 0), blade_travel(s_, l_), true);
    if (k == 4) stages_.settle("settle_layer", s_.settle_speed, s_.max_settle_time, density);
  }

  static constexpr std::uint64_t kCheckpointMagic = 0x31'6e'75'72'63'65'72;  // "recrun1"
  // The engine's sources (engine/CMakeLists.txt): another build may take other steps.
  static constexpr const char* kEngineBuild = RECOAT_ENGINE_SOURCE_HASH;

  // The process simulation's overlap peak, with its stage found from the stages' step counts (its
  // steps count from the end of the first settle, steps_offset_ into the run).
  ProcessOverlapPeak process_peak(const std::vector<StageTiming>& timings) const {
    const OverlapPeak pk = process_->overlap_peak();
    ProcessOverlapPeak out;
    out.relative = pk.relative;
    out.time = time_offset_ + pk.time;
    out.particle_id = pk.particle_id;
    out.partner_id = pk.partner_id;
    if (pk.wall >= 0) out.wall = process_->wall(static_cast<std::size_t>(pk.wall)).name;
    out.position = Vec3(pk.position[0], pk.position[1], pk.position[2]);
    std::uint64_t end = steps_offset_;
    for (const StageTiming& t : timings) {
      if (t.stage == "settle") continue;  // the first settle: another simulation
      end += t.steps;
      out.stage = t.stage;
      if (steps_offset_ + pk.step <= end) break;
    }
    return out;
  }

  double wall_time_so_far() const {
    return wall_before_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - started_).count();
  }

  // Called by the stage runner at a safe point of a process stage.
  void save_checkpoint() {
    detail::StateWriter w;
    w.put(kCheckpointMagic);
    w.put(std::string(kEngineBuild));
    w.put<std::uint64_t>(out_.particles_total), w.put<std::uint64_t>(out_.particles_lost);
    w.put(out_.peak_overlap), w.put(out_.reservoir_packing_fraction), w.put(out_.settled_bed_reused);
    w.put(time_offset_), w.put(steps_offset_), w.put(rise_), w.put(bed_peak_overlap_);
    w.put(wall_time_so_far());
    stages_.save(w);
    w.put(process_->save_state());
    checkpoints_->save(w.take());
  }

  // Continues from the store's checkpoint, if there is one that fits this run.
  bool resume() {
    if (!checkpoints_) return false;
    try {
      const std::optional<std::string> bytes = checkpoints_->load();  // may refuse another spec's
      if (!bytes) return false;
      detail::StateReader r(*bytes);
      if (r.get<std::uint64_t>() != kCheckpointMagic) detail::StateReader::fail("not a recoating run's checkpoint");
      std::string build;
      r.get(build);
      if (build != kEngineBuild) throw std::invalid_argument("a checkpoint of another engine build");
      if (r.get<std::uint64_t>() != out_.particles_total) throw std::invalid_argument("another spec's checkpoint");
      const auto lost = r.get<std::uint64_t>();
      const auto peak = r.get<double>(), packing = r.get<double>();
      const bool reused = r.get<bool>();
      const auto time_offset = r.get<double>();
      const auto steps_offset = r.get<std::uint64_t>();
      const auto rise = r.get<double>(), bed_peak = r.get<double>(), wall_before = r.get<double>();
      StageRunner stages = stages_;
      stages.restore(r);
      if (stages.stage() < 1) detail::StateReader::fail("checkpoint before the process stages");
      std::string sim_state;
      r.get(sim_state);
      if (!r.done()) detail::StateReader::fail("bytes after the end");
      auto sim = std::make_unique<Simulation>(prepared_.scene, s_.options);
      sim->restore_state(sim_state);
      // It fits: take it.
      out_.particles_lost = lost, out_.peak_overlap = peak, out_.reservoir_packing_fraction = packing;
      out_.settled_bed_reused = reused;
      time_offset_ = time_offset, steps_offset_ = steps_offset, rise_ = rise, bed_peak_overlap_ = bed_peak;
      wall_before_ = wall_before;
      stages_ = std::move(stages);
      process_ = std::move(sim);
      stages_.attach(*process_, time_offset_, [this] { return walls_now(); });
      out_.resumed_at_step = steps_offset_ + process_->steps_done();
      out_.wall_time_before_resume = wall_before_;
      return true;
    } catch (const std::invalid_argument& e) {
      stages_.warnings.push_back(std::string("checkpoint not used (") + e.what() + "): the run started over");
      return false;
    }
  }

  // Steps expected per stage for the overall fraction: settles start at max_settle_time / 4 and
  // later ones take the first settle's count; dose and spread are set when they are computed.
  std::vector<double> expected_steps() const {
    const double dt = planned_time_step(prepared_.scene, s_.options), settle = 0.25 * s_.max_settle_time / dt;
    const double rise = 1.5 * s_.nominal_thickness * s_.bed_length / s_.reservoir_length;
    return {settle, rise / (s_.piston_speed * dt), settle, blade_travel(s_, l_) / (s_.blade_speed * dt), settle};
  }

  void later_settles_take(double steps) {
    stages_.set_expected(2, std::max(steps, 1.0));
    stages_.set_expected(4, std::max(steps, 1.0));
  }

  // The reservoir settled in its own scene, or its cached copy; the whole process then goes on
  // in a fresh Simulation of the whole scene from its particles either way.
  SettledBed first_settle() {
    const std::string key = store_ ? settling_key(s_) : std::string();
    std::optional<SettledBed> cached = store_ ? store_->load(key) : std::nullopt;
    if (cached && cached->particles_placed != out_.particles_total) cached.reset();  // not this spec's
    out_.settled_bed_reused = cached.has_value();
    if (cached) {
      later_settles_take(double(cached->steps));
      stages_.set_expected(0, std::max(double(cached->steps), 1.0));
      stages_.skip("settle", double(cached->steps));
      stages_.warnings.insert(stages_.warnings.end(), cached->warnings.begin(), cached->warnings.end());
      if (s_.stage_snapshots) stages_.snapshots.push_back({"settle", cached->time, cached->particles, parked_walls_});
      start_process(*cached);
      return std::move(*cached);
    }
    Simulation reservoir(reservoir_scene(s_, l_, prepared_.scene.particles), s_.options);
    stages_.attach(reservoir, 0.0, [this] { return parked_walls_; });
    stages_.settle("settle", s_.settle_speed, s_.max_settle_time, s_.material.density);
    later_settles_take(double(reservoir.steps_done()));
    SettledBed bed;
    bed.particles = reservoir.snapshot();
    bed.time = reservoir.time();
    bed.steps = reservoir.steps_done();
    bed.peak_overlap = reservoir.diagnostics().peak_relative_overlap;
    bed.particles_placed = out_.particles_total;
    bed.warnings = stages_.warnings;
    if (store_) store_->save(key, bed);
    start_process(bed);
    return bed;
  }

  void start_process(const SettledBed& bed) {
    Scene scene = std::move(prepared_.scene);
    scene.particles = particles_of(bed.particles);
    process_ = std::make_unique<Simulation>(std::move(scene), s_.options);
    stages_.attach(*process_, bed.time, [this] { return walls_now(); });
    time_offset_ = bed.time;
    steps_offset_ = bed.steps;
  }

  std::vector<Wall> walls_now() const {
    std::vector<Wall> w;
    for (std::size_t i = 0; i < process_->wall_count(); ++i) w.push_back(process_->wall(i));
    return w;
  }

  RecoatingResult finish() {
    const auto snap = process_->snapshot();
    measure(s_, snap, out_);
    for (const auto& r : process_->removed()) {
      if (r.position.x() > s_.bed_length + l_.w) {
        ++out_.particles_overflow;
      } else {
        ++out_.particles_lost;
        out_.lost_particles.push_back(r);
        out_.lost_particles.back().time += time_offset_;
      }
    }
    if (auto w = lost_warning(s_, l_, out_.lost_particles); !w.empty()) stages_.warnings.push_back(std::move(w));
    out_.time_step = process_->time_step();
    out_.threads = process_->threads();
    out_.steps = steps_offset_ + process_->steps_done();
    out_.peak_overlap = std::max(bed_peak_overlap_, process_->diagnostics().peak_relative_overlap);
    out_.process_overlap_peak = process_peak(stages_.timings);
    out_.simulated_time = time_offset_ + process_->time();
    out_.final_particles = snap;
    out_.final_walls = walls_now();
    out_.warnings = std::move(stages_.warnings);
    out_.stage_timings = std::move(stages_.timings);
    out_.snapshots = std::move(stages_.snapshots);
    return std::move(out_);
  }

  const RecoatingSpec& s_;
  Prepared prepared_;
  const Layout l_;
  const std::vector<Wall> parked_walls_;  // the whole scene's walls where they start
  SettledBedStore* store_;
  CheckpointStore* checkpoints_;
  StageRunner stages_;
  std::unique_ptr<Simulation> process_;
  double time_offset_ = 0;  // simulated time and steps of the first settle
  std::uint64_t steps_offset_ = 0;
  double rise_ = 0;              // the dose's piston rise [m]
  double bed_peak_overlap_ = 0;  // of the first settle
  std::chrono::steady_clock::time_point started_ = std::chrono::steady_clock::now();
  double wall_before_ = 0;       // [s] spent by interrupted attempts before the checkpoint resumed
  bool checkpoint_failed_ = false;
  RecoatingResult out_;
};

}  // namespace

Scene recoating_scene(const RecoatingSpec& s) { return prepare(s).scene; }

RunPlan plan_recoating(const RecoatingSpec& s) {
  const Prepared p = prepare(s);
  require_all_placed(p.scene, s);
  // The reservoir's scene has a subset of the whole scene's laws: its step is no smaller.
  const double dt = planned_time_step(p.scene, s.options);
  // The automatic dose lifts the settled powder's top, somewhere above the domain floor, to
  // the bed edges and then by dose_layers layers.
  const double steps = 3 * settle_step_bound(s.max_settle_time, dt) +
                       std::ceil(dose(s, p.layout.z_min) / (s.piston_speed * dt)) +
                       std::ceil(blade_travel(s, p.layout) / (s.blade_speed * dt));
  return RunPlan::of(dt, steps);
}

RecoatingResult run_recoating(const RecoatingSpec& s, const RecoatingProgress& progress, SettledBedStore* store,
                              CheckpointStore* checkpoints) {
  return RecoatingRun(s, progress, store, checkpoints).run();
}

}  // namespace recoat
