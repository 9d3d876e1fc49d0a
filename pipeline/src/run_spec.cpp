// The job of one spec, shared by `recoat run` and the server's workers.
#include "recoat/run_spec.hpp"
#include "recoat/settled_bed_folder.hpp"

#include <chrono>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

#include "recoat/atomic_file.hpp"
#include "recoat/result_file.hpp"
#include "recoat/sha256.hpp"
#include "recoat/spec_json.hpp"

namespace recoat {
namespace fs = std::filesystem;

namespace {

std::string csv_particles(const ParticleSnapshot& p) {
  std::ostringstream s;
  s.precision(10);
  s << "id,x,y,z,r,vx,vy,vz\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    s << p.id[i] << ',' << p.position[i].x() << ',' << p.position[i].y() << ',' << p.position[i].z() << ','
      << p.radius[i] << ',' << p.velocity[i].x() << ',' << p.velocity[i].y() << ',' << p.velocity[i].z() << '\n';
  return s.str();
}

std::string line(const char* fmt, auto... args) {
  char buf[512];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return std::string(buf) + "\n";
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

// The files every kind ends with: the particles as CSV and the metrics document, both renamed
// into place last (after the kind's HDF5 files).
RunOutcome finish(const fs::path& out, std::string kind, std::string metrics_file, nlohmann::json metrics,
                  const ParticleSnapshot& particles, double wall_time, std::vector<std::string> warnings,
                  std::string summary) {
  write_file_atomically(out / "particles.csv", csv_particles(particles));
  write_file_atomically(out / metrics_file, metrics.dump(2) + "\n");
  return {std::move(kind), std::move(metrics), std::move(metrics_file), std::move(warnings), std::move(summary),
          wall_time};
}

RunOutcome run_custom_kind(const nlohmann::json& doc, const std::string& text, const fs::path& out, int threads,
                           const RunProgressFn& progress) {
  CustomSpec spec = parse_custom_spec(doc);
  if (threads >= 0) spec.options.threads = threads;
  const auto t0 = std::chrono::steady_clock::now();
  const CustomResult r = run_custom(spec, [&](double f) { return !progress || progress({"run", f, f, 0, 1}); });
  RunInfo info{seconds_since(t0), spec.options.threads};
  fs::create_directories(out);
  write_trajectory_files(out, r, text);
  return finish(out, "custom", "diagnostics.json", custom_json(r, info), r.frames.back().particles, info.wall_time, {},
                line("%zu frames, %llu steps of %.3g s, %zu removed", r.frames.size(),
                     static_cast<unsigned long long>(r.steps), r.time_step, r.removed.size()));
}

RunOutcome run_packing_kind(const nlohmann::json& doc, const std::string& text, const fs::path& out, int threads,
                            const RunProgressFn& progress) {
  PackingSpec spec = parse_packing_spec(doc);
  if (threads >= 0) spec.options.threads = threads;
  const auto t0 = std::chrono::steady_clock::now();
  const PackingResult r =
      run_packing(spec, [&](double f) { return !progress || progress({"settle", f, f, 0, 1}); });
  RunInfo info{seconds_since(t0), spec.options.threads};
  CustomResult frame;
  frame.frames.push_back({r.simulated_time, r.particles, {}, {}, r.walls});
  frame.domain = r.domain;
  fs::create_directories(out);
  write_trajectory_files(out, frame, text);
  return finish(out, "packing", "metrics.json", packing_json(r, info), r.particles, info.wall_time, r.warnings,
                line("bulk packing fraction %.3f, bed height %.1f um, coordination %.2f", r.bulk_packing_fraction,
                     1e6 * r.bed_height, r.coordination_number));
}

// The checkpoint as one file: a header line naming the build and the spec (its canonical
// text's hash), then the engine's bytes. A file of another spec or build is refused.
class CheckpointFile : public CheckpointStore {
 public:
  CheckpointFile(const RunCheckpoint& c, const nlohmann::json& doc)
      : c_(c), header_(std::string("recoat-checkpoint 1 ") + RECOAT_VERSION + " " + sha256_hex(doc.dump()) + "\n") {}
  std::optional<std::string> load() override {
    std::ifstream in(c_.file, std::ios::binary);
    if (!in) return std::nullopt;
    std::ostringstream all;
    all << in.rdbuf();
    std::string bytes = std::move(all).str();
    if (bytes.compare(0, header_.size(), header_) != 0)
      throw std::invalid_argument("the checkpoint file " + c_.file.filename().string() + " is of another spec or build");
    return bytes.substr(header_.size());
  }
  void save(const std::string& state) override { write_file_atomically(c_.file, header_ + state); }
  double interval() const override { return c_.interval; }

 private:
  RunCheckpoint c_;
  std::string header_;
};

RunOutcome run_recoating_kind(const nlohmann::json& doc, const std::string& text, const fs::path& out, int threads,
                              const RunProgressFn& progress, const fs::path& settled_beds,
                              std::uintmax_t settled_beds_max_bytes, const RunCheckpoint& checkpoint) {
  RecoatingSpec spec = parse_recoating_spec(doc);
  if (threads >= 0) spec.options.threads = threads;
  const auto t0 = std::chrono::steady_clock::now();
  std::optional<SettledBedFolder> cache;
  if (!settled_beds.empty()) cache.emplace(settled_beds, settled_beds_max_bytes);
  std::optional<CheckpointFile> checkpoints;
  if (!checkpoint.file.empty()) checkpoints.emplace(checkpoint, doc);
  const RecoatingResult r = run_recoating(
      spec,
      [&](const RecoatingStage& s) {
        const double overall = s.overall > 0 ? s.overall : (s.index + s.fraction) / s.count;
        return !progress || progress({s.name, s.fraction, overall, s.index, s.count});
      },
      cache ? &*cache : nullptr, checkpoints ? &*checkpoints : nullptr);
  RunInfo info{r.wall_time_before_resume + seconds_since(t0), r.threads};
  fs::create_directories(out);
  write_result_files(out, r, text);
  const LayerMetrics& m = r.metrics;
  return finish(
      out, "recoating", "metrics.json", metrics_json(r, info), r.final_particles, info.wall_time, r.warnings,
      line("packing fraction %.3f +- %.3f, layer height %.1f um (t/t0 = %.2f) +- %.1f um, blank bins %.1f %%",
           m.packing_fraction.mean(), m.packing_fraction.stddev(), 1e6 * m.layer_height,
           m.layer_height / m.nominal_thickness, 1e6 * m.layer_height_std, 100 * m.empty_bin_fraction) +
          line("particles: %zu total, %zu in the layer, %zu overflow, %zu lost; %.1f s wall time", r.particles_total,
               r.particles_in_layer, r.particles_overflow, r.particles_lost, info.wall_time) +
          (r.resumed_at_step ? line("continued from a checkpoint at step %llu of %llu",
                                    static_cast<unsigned long long>(r.resumed_at_step),
                                    static_cast<unsigned long long>(r.steps))
                             : std::string()));
}

}  // namespace

nlohmann::json parse_spec_document(const std::string& text) { return parse_json_document(text); }

SpecPlan plan_spec(const nlohmann::json& doc) {
  SpecPlan p;
  p.kind = spec_kind(doc);
  if (doc.is_object() && doc.contains("name") && doc["name"].is_string()) p.name = doc["name"].get<std::string>();
  RunPlan run;
  if (p.kind == "custom") {
    const CustomSpec s = parse_custom_spec(doc);
    p.particles = s.scene.particles.size();
    run = plan_custom(s);
  } else if (p.kind == "packing") {
    const PackingSpec s = parse_packing_spec(doc);
    p.particles = s.particles;
    run = plan_packing(s);
  } else {
    const RecoatingSpec s = parse_recoating_spec(doc);
    p.particles = s.particles;
    run = plan_recoating(s);
  }
  p.time_step = run.time_step;
  p.max_steps = run.max_steps;
  p.max_simulated_time = run.max_simulated_time;
  p.max_particle_steps = double(p.particles) * run.max_steps;
  return p;
}

RunOutcome run_spec(const nlohmann::json& doc, const std::string& text, const fs::path& out, int threads,
                    const RunProgressFn& progress, const fs::path& settled_beds,
                    std::uintmax_t settled_beds_max_bytes, const RunCheckpoint& checkpoint) {
  const std::string kind = spec_kind(doc);
  if (kind == "custom") return run_custom_kind(doc, text, out, threads, progress);
  if (kind == "packing") return run_packing_kind(doc, text, out, threads, progress);
  return run_recoating_kind(doc, text, out, threads, progress, settled_beds, settled_beds_max_bytes, checkpoint);
}


}  // namespace recoat
