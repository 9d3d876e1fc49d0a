// recoat: the local runner. A thin layer over the engine and the spec library.
//   recoat run SPEC.json -o DIR [--threads N] [--settled-beds CACHE_DIR]
//              [--progress-file FILE] [--outcome FILE]
//                                                 any spec kind; DIR/metrics.json, result.h5, particles.csv;
//                                                 recoating runs load/save the first settle in CACHE_DIR;
//                                                 FILE: progress as JSON (rewritten every second), and
//                                                 how the run ended (what a Slurm job reports back)
//   recoat validate SPEC.json                     check a spec, list every bad field
//   recoat plot DIR                               PNGs of the layer and the fields from DIR/result.h5
//   recoat render DIR                             3D top and side views of the final layer (ParaView)
//   recoat analyze PARTICLES --nominal-thickness T0 --window X0:X1,Y0:Y1 -o DIR
//                  [--floor Z] [--periodic-y P]   layer metrics of any particle set: a CSV with
//                  [--ray-spacing D] [--profile-cell C] [--bin-size B]
//                                                 x,y,z,r columns in m, or our result.h5 / trajectory.h5;
//                                                 D, C, B default to the spec's metrics defaults
// Exit codes: 0 done, 2 bad usage or invalid spec, 3 unstable run, 4 render without ParaView,
// 130 cancelled (Ctrl-C), 1 anything else. Results are written to temporary names and renamed at the end, so an
// interrupted run never leaves a half-written result.
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "recoat/atomic_file.hpp"
#include "recoat/particles_csv.hpp"
#include "recoat/result_file.hpp"
#include "recoat/run_errors.hpp"
#include "recoat/run_spec.hpp"
#include "recoat/spec_json.hpp"

namespace fs = std::filesystem;
using namespace recoat;

namespace {

std::atomic<bool> g_interrupted{false};
void on_signal(int) { g_interrupted = true; }

int usage() {
  std::fputs(
      "usage:\n"
      "  recoat run SPEC.json -o DIR [--threads N] [--settled-beds CACHE_DIR] [--progress-file FILE] [--outcome FILE]\n"
      "             [--checkpoint FILE [--checkpoint-seconds S]]   (recoating: keep one every S s, default 600,\n"
      "             and on Ctrl-C; the same command again continues from it)\n"
      "  recoat validate SPEC.json\n"
      "  recoat plot DIR\n"
      "  recoat render DIR\n"
      "  recoat analyze PARTICLES.csv|RESULT.h5 --nominal-thickness T0 --window X0:X1,Y0:Y1 -o DIR [--floor Z] [--periodic-y P]\n"
      "                 [--ray-spacing D] [--profile-cell C] [--bin-size B]",
      stderr);
  const LayerMetricsOptions d;  // the spec's metrics defaults, so the text cannot go stale
  std::fprintf(stderr, "   (metres; default: the spec's %g, %g, %g)\n", d.ray_spacing, d.profile_cell, d.bin_size);
  return 2;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void print_errors(const InvalidScene& e) {
  std::fprintf(stderr, "invalid spec (%zu problem%s):\n", e.errors().size(), e.errors().size() == 1 ? "" : "s");
  for (const auto& f : e.errors())
    std::fprintf(stderr, "  %s = %s  (allowed: %s)\n", f.field.c_str(), f.value.c_str(), f.allowed.c_str());
}

// Progress: a bar redrawn in place on a terminal, plain lines every 10 % otherwise.
class ProgressView {
 public:
  ProgressView() : tty_(isatty(STDERR_FILENO)), start_(std::chrono::steady_clock::now()) {}
  bool update(const RunProgress& s) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double eta = s.overall > 0.02 ? elapsed * (1 - s.overall) / s.overall : -1;
    char eta_text[32] = "--";
    if (eta >= 0) std::snprintf(eta_text, sizeof eta_text, "%.0f s", eta);
    if (tty_) {
      const int width = 30, filled = static_cast<int>(s.overall * width);
      std::fprintf(stderr, "\r[%-*s] %3.0f%%  stage %zu/%zu %-12s %3.0f%%  elapsed %.0f s  ETA %s   ", width,
                   std::string(filled, '#').c_str(), 100 * s.overall, s.stage_index + 1, s.stage_count,
                   s.stage.c_str(), 100 * s.fraction, elapsed, eta_text);
      if (s.stage_index + 1 == s.stage_count && s.fraction >= 1.0) std::fputc('\n', stderr);
    } else {
      const int decile = static_cast<int>(s.fraction * 10);
      if (s.stage != last_stage_ || decile > last_decile_) {
        std::fprintf(stderr, "progress: stage %zu/%zu %s %.0f%% (overall %.0f%%, elapsed %.0f s, ETA %s)\n",
                     s.stage_index + 1, s.stage_count, s.stage.c_str(), 100 * s.fraction, 100 * s.overall, elapsed,
                     eta_text);
        last_stage_ = s.stage;
        last_decile_ = decile;
      }
    }
    return !g_interrupted;
  }

 private:
  bool tty_;
  std::chrono::steady_clock::time_point start_;
  std::string last_stage_;
  int last_decile_ = -1;
};

// --outcome: how the run ended, for a program that started it on another machine (the server's
// Slurm executor): {"status": "succeeded", kind, metrics_file, summary, wall_time, warnings},
// {"status": "failed", "error": ...} in the server's own words, or {"status": "cancelled"}.
void write_outcome(const std::string& path, const nlohmann::json& outcome) {
  if (!path.empty()) write_file_atomically(path, outcome.dump(2) + "\n");
}

int cmd_run(int argc, char** argv) {
  std::string spec_path, out, settled_beds, progress_file, outcome_file;
  int threads = -1;
  RunCheckpoint checkpoint;
  for (int a = 0; a < argc; ++a) {
    const std::string k = argv[a];
    if ((k == "-o" || k == "--out") && a + 1 < argc) out = argv[++a];
    else if (k == "--threads" && a + 1 < argc) threads = std::stoi(argv[++a]);
    else if (k == "--settled-beds" && a + 1 < argc) settled_beds = argv[++a];
    else if (k == "--progress-file" && a + 1 < argc) progress_file = argv[++a];
    else if (k == "--outcome" && a + 1 < argc) outcome_file = argv[++a];
    else if (k == "--checkpoint" && a + 1 < argc) checkpoint.file = argv[++a];
    else if (k == "--checkpoint-seconds" && a + 1 < argc) {
      char* end = nullptr;
      checkpoint.interval = std::strtod(argv[++a], &end);
      if (*end || !(checkpoint.interval > 0) || checkpoint.interval > 1e7) {
        std::fprintf(stderr, "recoat: --checkpoint-seconds = '%s': a number of seconds in (0, 1e7]\n", argv[a]);
        return 2;
      }
    }
    else if (spec_path.empty() && k[0] != '-') spec_path = k;
    else return usage();
  }
  if (spec_path.empty() || out.empty()) return usage();
  try {
    const std::string spec_text = read_file(spec_path);
    const nlohmann::json doc = parse_spec_document(spec_text);
    plan_spec(doc);  // every bad field before the output folder is made
    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);  // also Slurm's scancel and time limit
    ProgressView view;
    auto last_write = std::chrono::steady_clock::now() - std::chrono::seconds(10);
    const RunOutcome o = run_spec(
        doc, spec_text, out, threads,
        [&](const RunProgress& p) {
          const auto now = std::chrono::steady_clock::now();
          if (!progress_file.empty() && now - last_write >= std::chrono::seconds(1)) {
            write_file_atomically(progress_file, nlohmann::json{{"overall", p.overall}, {"stage", p.stage},
                                                                {"fraction", p.fraction}}.dump() + "\n");
            last_write = now;
          }
          return view.update(p);
        },
        settled_beds, SettledBedFolder::kDefaultMaxBytes, checkpoint);
    write_outcome(outcome_file, {{"status", "succeeded"}, {"kind", o.kind}, {"metrics_file", o.metrics_file},
                                 {"summary", o.summary}, {"wall_time", o.wall_time}, {"warnings", o.warnings}});
    std::fputs(o.summary.c_str(), stdout);
    for (const auto& w : o.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
    std::printf("wrote %s/ (%s, %s)\n", out.c_str(), o.metrics_file.c_str(),
                o.kind == "recoating" ? "result.h5 + result-*.xmf for ParaView, particles.csv"
                                      : "trajectory.h5 + trajectory-particles.xmf for ParaView, particles.csv");
    return 0;
  } catch (const Cancelled&) {
    write_outcome(outcome_file, {{"status", "cancelled"}});
    throw;
  } catch (...) {
    write_outcome(outcome_file, {{"status", "failed"}, {"error", describe_run_failure(std::current_exception())}});
    throw;
  }
}

// Pictures through Debian's python3-matplotlib and python3-h5py (runner/plot_layer.py).
int cmd_plot(int argc, char** argv) {
  if (argc != 1) return usage();
  if (!fs::exists(fs::path(argv[0]) / "result.h5")) throw std::runtime_error(std::string(argv[0]) + "/result.h5 not found");
  const std::string python = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const std::string cmd = python + " '" RECOAT_PLOT_SCRIPT "' '" + std::string(argv[0]) + "'";
  const int rc = std::system(cmd.c_str());
  return rc == 0 ? 0 : 1;
}

// The final layer in 3D through ParaView's pvbatch (tools/render.sh runs tools/render.py, on a
// private Xvfb where there is no display). Exits 4, saying what to install, without ParaView.
int cmd_render(int argc, char** argv) {
  if (argc != 1) return usage();
  if (!fs::exists(fs::path(argv[0]) / "result-walls.xmf"))
    throw std::runtime_error(std::string(argv[0]) + "/result-walls.xmf not found (a recoating result of this version)");
  const int rc = std::system(("bash '" RECOAT_RENDER_SCRIPT "' '" + std::string(argv[0]) + "'").c_str());
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : 1;
}

int cmd_validate(int argc, char** argv) {
  if (argc != 1) return usage();
  const SpecPlan p = plan_spec(parse_spec_document(read_file(argv[0])));
  // The plan is what a server's cost limits are held against (--max-particle-steps, --max-simulated-time).
  std::printf("%s: valid (%s: %zu particles, time step %.3g s, at most %.3g steps = %.3g particle-steps, "
              "%.3g s simulated)\n",
              argv[0], p.kind.c_str(), p.particles, p.time_step, p.max_steps, p.max_particle_steps,
              p.max_simulated_time);
  return 0;
}

// A length flag of `recoat analyze` [m], in (lo, hi] (or [lo, hi]), or an error naming it.
double length_flag(const std::string& flag, const std::string& text, double lo, double hi, bool with_lo = false) {
  char* end = nullptr;
  const double x = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !(with_lo ? x >= lo : x > lo) || !(x <= hi)) {
    std::ostringstream allowed;
    allowed << "a length in metres in " << (with_lo ? "[" : "(") << lo << ", " << hi << "]";
    throw InvalidScene({{flag, text, allowed.str()}});
  }
  return x;
}

int cmd_analyze(int argc, char** argv) {
  std::string csv, out, window;
  LayerMetricsOptions o;  // the spec's metrics defaults (schemas/recoating-spec.schema.json, metrics.*)
  bool have_t0 = false;
  for (int a = 0; a < argc; ++a) {
    const std::string k = argv[a];
    auto next = [&]() -> std::string { return a + 1 < argc ? argv[++a] : ""; };
    if (k == "-o" || k == "--out") out = next();
    else if (k == "--nominal-thickness") o.nominal_thickness = length_flag(k, next(), 0, 0.1), have_t0 = true;
    else if (k == "--window") window = next();
    else if (k == "--floor") o.floor_z = length_flag(k, next(), -1, 1);
    else if (k == "--periodic-y") o.window.periodic_y = length_flag(k, next(), 0, 1, true);
    // The same ranges as the spec's metrics fields.
    else if (k == "--ray-spacing") o.ray_spacing = length_flag(k, next(), 0, 1e-3);
    else if (k == "--profile-cell") o.profile_cell = length_flag(k, next(), 0, 1e-2);
    else if (k == "--bin-size") o.bin_size = length_flag(k, next(), 0, 1e-2);
    else if (csv.empty() && k[0] != '-') csv = k;
    else return usage();
  }
  if (csv.empty() || out.empty() || !have_t0) return usage();
  if (!window.empty() && std::sscanf(window.c_str(), "%lf:%lf,%lf:%lf", &o.window.x0, &o.window.x1, &o.window.y0,
                                     &o.window.y1) != 4)
    throw InvalidScene({{"--window", window, "X0:X1,Y0:Y1 in metres"}});
  if (!window.empty()) {  // each resolution must tile the window, named by its flag
    const double lx = o.window.x1 - o.window.x0, ly = o.window.y1 - o.window.y0;
    std::ostringstream w;
    w << lx << " m x " << ly << " m";
    for (const auto& [flag, cell] : {std::pair<const char*, double>{"--ray-spacing", o.ray_spacing},
                                     {"--profile-cell", o.profile_cell},
                                     {"--bin-size", o.bin_size}})
      if (lx > 0 && ly > 0 && (!divides_into_cells(lx, cell) || !divides_into_cells(ly, cell))) {
        std::ostringstream v;
        v << cell;
        throw InvalidScene({{flag, v.str(), "a length dividing the window (" + w.str() + ") into whole cells"}});
      }
  }
  std::vector<Vec3> centres;
  std::vector<double> radii;
  const bool hdf5 = csv.size() > 3 && csv.substr(csv.size() - 3) == ".h5";
  if (hdf5) read_particles_h5(csv, centres, radii);
  if (!hdf5) {
    std::ifstream in(csv);
    if (!in) throw std::runtime_error("cannot read " + csv);
    read_particles_csv(in, csv, centres, radii);
  }
  LayerMetrics m;
  try {
    m = measure_layer(centres, radii, o);
  } catch (const std::invalid_argument& e) {
    throw InvalidScene({{"metrics", "", e.what()}});
  }
  fs::create_directories(out);
  nlohmann::json j = layer_metrics_json(m);
  j["particles"] = {{"total", centres.size()}, {"in_window", m.particles_in_window}};
  write_file_atomically(fs::path(out) / "metrics.json", j.dump(2) + "\n");
  std::printf("packing fraction %.3f +- %.3f, layer height %.1f um +- %.1f um; wrote %s/metrics.json\n",
              m.packing_fraction.mean(), m.packing_fraction.stddev(), 1e6 * m.layer_height, 1e6 * m.layer_height_std,
              out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string cmd = argv[1];
  try {
    if (cmd == "run") return cmd_run(argc - 2, argv + 2);
    if (cmd == "validate") return cmd_validate(argc - 2, argv + 2);
    if (cmd == "analyze") return cmd_analyze(argc - 2, argv + 2);
    if (cmd == "plot") return cmd_plot(argc - 2, argv + 2);
    if (cmd == "render") return cmd_render(argc - 2, argv + 2);
    if (cmd == "--help" || cmd == "-h") return usage(), 0;
    return usage();
  } catch (const InvalidScene& e) {
    print_errors(e);
    return 2;
  } catch (const UnstableRun& e) {
    std::fprintf(stderr, "\nrun stopped: %s\nno results were written.\n", e.what());
    return 3;
  } catch (const Cancelled&) {
    std::fprintf(stderr, "\ncancelled; no results were written.\n");
    return 130;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
}
