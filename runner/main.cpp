// recoat: the local runner. A thin layer over the engine and the spec library.
//   recoat run SPEC.json -o DIR [--threads N]     the recoating process; DIR/metrics.json, result.h5, particles.csv
//   recoat validate SPEC.json                     check a spec, list every bad field
//   recoat plot DIR                               PNGs of the layer and the fields from DIR/result.h5
//   recoat analyze PARTICLES --nominal-thickness T0 --window X0:X1,Y0:Y1 -o DIR
//                  [--floor Z] [--periodic-y P]   layer metrics of any particle set: a CSV with
//                                                 x,y,z,r columns in m, or our result.h5 / trajectory.h5
// Exit codes: 0 done, 2 bad usage or invalid spec, 3 unstable run, 130 cancelled (Ctrl-C),
// 1 anything else. Results are written to temporary names and renamed at the end, so an
// interrupted run never leaves a half-written result.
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

#include "recoat/result_file.hpp"
#include "recoat/spec_json.hpp"

namespace fs = std::filesystem;
using namespace recoat;

namespace {

std::atomic<bool> g_interrupted{false};
void on_signal(int) { g_interrupted = true; }

int usage() {
  std::fputs(
      "usage:\n"
      "  recoat run SPEC.json -o DIR [--threads N]\n"
      "  recoat validate SPEC.json\n"
      "  recoat plot DIR\n"
      "  recoat analyze PARTICLES.csv|RESULT.h5 --nominal-thickness T0 --window X0:X1,Y0:Y1 -o DIR [--floor Z] [--periodic-y P]\n",
      stderr);
  return 2;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("cannot read " + path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Writes `content` to dir/name through a temporary file and a rename.
void write_atomically(const fs::path& dir, const std::string& name, const std::string& content) {
  const fs::path tmp = dir / ("." + name + ".tmp"), dst = dir / name;
  {
    std::ofstream out(tmp, std::ios::binary);
    out << content;
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
  }
  fs::rename(tmp, dst);
}

void print_errors(const InvalidScene& e) {
  std::fprintf(stderr, "invalid spec (%zu problem%s):\n", e.errors().size(), e.errors().size() == 1 ? "" : "s");
  for (const auto& f : e.errors())
    std::fprintf(stderr, "  %s = %s  (allowed: %s)\n", f.field.c_str(), f.value.c_str(), f.allowed.c_str());
}

std::string csv_particles(const ParticleSnapshot& p) {
  std::ostringstream s;
  s.precision(10);
  s << "id,x,y,z,r,vx,vy,vz\n";
  for (std::size_t i = 0; i < p.size(); ++i)
    s << p.id[i] << ',' << p.position[i].x() << ',' << p.position[i].y() << ',' << p.position[i].z() << ','
      << p.radius[i] << ',' << p.velocity[i].x() << ',' << p.velocity[i].y() << ',' << p.velocity[i].z() << '\n';
  return s.str();
}

// Progress: a bar redrawn in place on a terminal, plain lines every 10 % otherwise.
class ProgressView {
 public:
  ProgressView() : tty_(isatty(STDERR_FILENO)), start_(std::chrono::steady_clock::now()) {}
  bool update(const RecoatingStage& s) {
    const double overall = s.overall > 0 ? s.overall : (s.index + s.fraction) / s.count;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double eta = overall > 0.02 ? elapsed * (1 - overall) / overall : -1;
    char eta_text[32] = "--";
    if (eta >= 0) std::snprintf(eta_text, sizeof eta_text, "%.0f s", eta);
    if (tty_) {
      const int width = 30, filled = static_cast<int>(overall * width);
      std::fprintf(stderr, "\r[%-*s] %3.0f%%  stage %zu/%zu %-12s %3.0f%%  elapsed %.0f s  ETA %s   ", width,
                   std::string(filled, '#').c_str(), 100 * overall, s.index + 1, s.count, s.name.c_str(),
                   100 * s.fraction, elapsed, eta_text);
      if (s.index + 1 == s.count && s.fraction >= 1.0) std::fputc('\n', stderr);
    } else {
      const int decile = static_cast<int>(s.fraction * 10);
      if (s.name != last_stage_ || decile > last_decile_) {
        std::fprintf(stderr, "progress: stage %zu/%zu %s %.0f%% (overall %.0f%%, elapsed %.0f s, ETA %s)\n",
                     s.index + 1, s.count, s.name.c_str(), 100 * s.fraction, 100 * overall, elapsed, eta_text);
        last_stage_ = s.name;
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

// Prepares the output folder and Ctrl-C handling, runs work(progress view) and times it.
template <class Work>
auto timed_run(const std::string& out, Work&& work) {
  fs::create_directories(out);
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  ProgressView view;
  const auto t0 = std::chrono::steady_clock::now();
  auto result = work(view);
  RunInfo info;
  info.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return std::pair{std::move(result), info};
}

// `custom`: the trajectory (trajectory.h5 + .xmf) and the diagnostics of every frame.
int run_custom_kind(const nlohmann::json& doc, const std::string& text, const std::string& out, int threads) {
  CustomSpec spec = parse_custom_spec(doc);
  if (threads >= 0) spec.options.threads = threads;
  const auto [r, info] = timed_run(out, [&](ProgressView& view) {
    return run_custom(spec, [&](double f) { return view.update({"run", f, 0, 1}); });
  });
  write_trajectory_files(out, r, text);
  write_atomically(out, "diagnostics.json", custom_json(r, info).dump(2) + "\n");
  write_atomically(out, "particles.csv", csv_particles(r.frames.back().particles));
  std::printf("%zu frames, %llu steps of %.3g s, %zu removed; wrote %s/trajectory.h5 (+ .xmf), diagnostics.json, particles.csv\n",
              r.frames.size(), static_cast<unsigned long long>(r.steps), r.time_step, r.removed.size(), out.c_str());
  return 0;
}

// `packing`: metrics.json (bulk packing, profile against height), the settled particles.
int run_packing_kind(const nlohmann::json& doc, const std::string& text, const std::string& out, int threads) {
  PackingSpec spec = parse_packing_spec(doc);
  if (threads >= 0) spec.options.threads = threads;
  const auto [r, info] = timed_run(out, [&](ProgressView& view) {
    return run_packing(spec, [&](double f) { return view.update({"settle", f, 0, 1}); });
  });
  CustomResult frame;
  frame.frames.push_back({r.simulated_time, r.particles, {}, {}});
  write_trajectory_files(out, frame, text);
  write_atomically(out, "particles.csv", csv_particles(r.particles));
  write_atomically(out, "metrics.json", packing_json(r, info).dump(2) + "\n");
  std::printf("bulk packing fraction %.3f, bed height %.1f um, coordination %.2f; wrote %s/metrics.json, trajectory.h5, particles.csv\n",
              r.bulk_packing_fraction, 1e6 * r.bed_height, r.coordination_number, out.c_str());
  for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  return 0;
}

int cmd_run(int argc, char** argv) {
  std::string spec_path, out;
  int threads = -1;
  for (int a = 0; a < argc; ++a) {
    const std::string k = argv[a];
    if ((k == "-o" || k == "--out") && a + 1 < argc) out = argv[++a];
    else if (k == "--threads" && a + 1 < argc) threads = std::stoi(argv[++a]);
    else if (spec_path.empty() && k[0] != '-') spec_path = k;
    else return usage();
  }
  if (spec_path.empty() || out.empty()) return usage();
  const std::string spec_text = read_file(spec_path);
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(spec_text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InvalidScene({{"(document)", "not JSON", std::string("valid JSON: ") + e.what()}});
  }
  if (spec_kind(doc) == "custom") return run_custom_kind(doc, spec_text, out, threads);
  if (spec_kind(doc) == "packing") return run_packing_kind(doc, spec_text, out, threads);
  RecoatingSpec spec = parse_recoating_spec(doc);
  if (threads >= 0) spec.options.threads = threads;
  auto [r, info] = timed_run(out, [&](ProgressView& view) {
    return run_recoating(spec, [&](const RecoatingStage& s) { return view.update(s); });
  });
  info.threads = r.threads;
  write_atomically(out, "particles.csv", csv_particles(r.final_particles));
  write_result_files(out, r, spec_text);
  nlohmann::json metrics = metrics_json(r, info);
  write_atomically(out, "metrics.json", metrics.dump(2) + "\n");
  std::printf("packing fraction %.3f +- %.3f, layer height %.1f um (t/t0 = %.2f) +- %.1f um, blank bins %.1f %%\n",
              r.metrics.packing_fraction.mean(), r.metrics.packing_fraction.stddev(), 1e6 * r.metrics.layer_height,
              r.metrics.layer_height / r.metrics.nominal_thickness, 1e6 * r.metrics.layer_height_std,
              100 * r.metrics.empty_bin_fraction);
  std::printf("particles: %zu total, %zu in the layer, %zu overflow, %zu lost; %.1f s wall time\n", r.particles_total,
              r.particles_in_layer, r.particles_overflow, r.particles_lost, info.wall_time);
  for (const auto& w : r.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
  std::printf("wrote %s/metrics.json, result.h5 (+ result-*.xmf for ParaView) and particles.csv\n", out.c_str());
  return 0;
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

int cmd_validate(int argc, char** argv) {
  if (argc != 1) return usage();
  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(read_file(argv[0]));
  } catch (const nlohmann::json::parse_error& e) {
    throw InvalidScene({{"(document)", "not JSON", std::string("valid JSON: ") + e.what()}});
  }
  const std::string kind = spec_kind(doc);
  if (kind == "custom") parse_custom_spec(doc);
  else if (kind == "packing") parse_packing_spec(doc);
  else parse_recoating_spec(doc);
  std::printf("%s: valid\n", argv[0]);
  return 0;
}

int cmd_analyze(int argc, char** argv) {
  std::string csv, out, window;
  LayerMetricsOptions o;
  bool have_t0 = false;
  for (int a = 0; a < argc; ++a) {
    const std::string k = argv[a];
    auto next = [&]() -> std::string { return a + 1 < argc ? argv[++a] : ""; };
    if (k == "-o" || k == "--out") out = next();
    else if (k == "--nominal-thickness") o.nominal_thickness = std::stod(next()), have_t0 = true;
    else if (k == "--window") window = next();
    else if (k == "--floor") o.floor_z = std::stod(next());
    else if (k == "--periodic-y") o.window.periodic_y = std::stod(next());
    else if (csv.empty() && k[0] != '-') csv = k;
    else return usage();
  }
  if (csv.empty() || out.empty() || !have_t0) return usage();
  if (!window.empty() && std::sscanf(window.c_str(), "%lf:%lf,%lf:%lf", &o.window.x0, &o.window.x1, &o.window.y0,
                                     &o.window.y1) != 4)
    throw InvalidScene({{"--window", window, "X0:X1,Y0:Y1 in metres"}});
  std::vector<Vec3> centres;
  std::vector<double> radii;
  const bool hdf5 = csv.size() > 3 && csv.substr(csv.size() - 3) == ".h5";
  if (hdf5) read_particles_h5(csv, centres, radii);
  std::ifstream in(hdf5 ? std::string("/dev/null") : csv);
  if (!in) throw std::runtime_error("cannot read " + csv);
  std::string header;
  std::getline(in, header);
  if (hdf5) header = "x,y,z,r";
  // Columns by name: x, y, z, r (other columns ignored).
  std::vector<std::string> cols;
  {
    std::stringstream h(header);
    std::string c;
    while (std::getline(h, c, ',')) cols.push_back(c);
  }
  auto col = [&](const char* name) {
    for (std::size_t i = 0; i < cols.size(); ++i)
      if (cols[i] == name) return static_cast<int>(i);
    throw InvalidScene({{csv + " header", header, std::string("columns including x,y,z,r; missing ") + name}});
  };
  const int cx = col("x"), cy = col("y"), cz = col("z"), cr = col("r");
  std::string line;
  for (std::size_t n = 2; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    std::vector<double> v;
    std::stringstream l(line);
    std::string c;
    while (std::getline(l, c, ',')) v.push_back(std::strtod(c.c_str(), nullptr));
    if (static_cast<int>(v.size()) <= std::max({cx, cy, cz, cr}) || !(v[cr] > 0))
      throw InvalidScene({{csv + ":" + std::to_string(n), line, "x,y,z,r numbers with r > 0"}});
    centres.emplace_back(v[cx], v[cy], v[cz]);
    radii.push_back(v[cr]);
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
  write_atomically(out, "metrics.json", j.dump(2) + "\n");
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
