// The engine's small default example: pour a few thousand Ti-6Al-4V particles of the paper's
// size distribution into a periodic box onto a substrate and let them settle, with the
// cohesive model of Meier et al. Prints progress and diagnostics; writes the settled particles
// (CSV, x,y,z,r in metres) and a summary (JSON) into --out.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>

#include "recoat/powder.hpp"
#include "recoat/simulation.hpp"

namespace {
void usage() {
  std::puts(
      "usage: recoat-settle-demo [--out DIR] [--particles N] [--surface-energy J/m^2] [--seed S] [--threads T] [--side M]\n"
      "  Settles N (default 2000) log-normal particles (median 34 um, [20, 44] um) in a side x side (default 1 x 1 mm)\n"
      "  periodic box on a substrate, gamma default 1e-4 J/m^2 (the paper's gamma_0).");
}
}  // namespace

int main(int argc, char** argv) {
  std::string out = "demo-output";
  std::size_t n = 2000;
  double gamma = 1e-4;
  std::uint64_t seed = 1;
  int threads = 0;
  double side = 1.0e-3;
  double max_overlap = recoat::SimulationOptions{}.max_relative_overlap;
  for (int a = 1; a < argc; ++a) {
    auto next = [&]() -> std::string {
      if (a + 1 >= argc) { usage(); std::exit(2); }
      return argv[++a];
    };
    if (!std::strcmp(argv[a], "--out")) out = next();
    else if (!std::strcmp(argv[a], "--particles")) n = std::stoul(next());
    else if (!std::strcmp(argv[a], "--surface-energy")) gamma = std::stod(next());
    else if (!std::strcmp(argv[a], "--seed")) seed = std::stoull(next());
    else if (!std::strcmp(argv[a], "--threads")) threads = std::stoi(next());
    else if (!std::strcmp(argv[a], "--side")) side = std::stod(next());
    else if (!std::strcmp(argv[a], "--max-overlap")) max_overlap = std::stod(next());
    else { usage(); return std::strcmp(argv[a], "--help") ? 2 : 0; }
  }

  recoat::Scene scene;
  const auto radii = recoat::sample_radii({}, n, seed);
  // Tall enough for the grid the particles start on.
  const double pitch = 2.0 * 22e-6 * 1.05;
  const double per_layer = std::floor(side / pitch) * std::floor(side / pitch);
  const double height = (std::ceil(n / per_layer) + 1) * pitch + 1e-4;
  scene.domain.lo = {0, 0, -1e-4};
  scene.domain.hi = {side, side, height};
  scene.domain.periodic[0] = scene.domain.periodic[1] = true;
  scene.particles = recoat::place_on_grid(radii, {0, 0, 0}, {side, side, height}, 0.05, 1.0, seed);
  auto& law = scene.interactions[0];
  law.adhesion.surface_energy = gamma;
  law.normal.stiffness = 0.05 * std::max(1.0, gamma / 1e-4);  // k_N scaled with gamma (docs/model.md 3)
  scene.walls.push_back({"substrate", recoat::Plane{{0, 0, 0}, {0, 0, 1}}, {0, 0, 0}, 0});

  recoat::SimulationOptions opt;
  opt.threads = threads;
  opt.max_relative_overlap = max_overlap;
  try {
    recoat::Simulation sim(scene, opt);
    std::printf("settling %zu particles, gamma = %.3g J/m^2, k_N = %.3g N/m, dt = %.3g s (bound %.3g s)\n",
                sim.particle_count(), gamma, law.normal.stiffness, sim.time_step(), sim.critical_time_step());
    const auto t0 = std::chrono::steady_clock::now();
    const std::uint64_t chunk = 1000;
    const double max_time = 0.25;  // [s]
    recoat::Diagnostics d;
    for (;;) {
      sim.run(chunk);
      d = sim.diagnostics();
      const double ke = d.kinetic_translational + d.kinetic_rotational;
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::printf("t = %7.4f s  step %7llu  KE = %9.3e J  at rest %5.1f %%  contacts/particle %.2f  max overlap %.3f (peak %.3f)  [%.1f s]\n",
                  d.time, static_cast<unsigned long long>(d.step), ke, 100.0 * d.at_rest / d.particles,
                  d.coordination_number, d.max_relative_overlap, d.peak_relative_overlap, wall);
      std::fflush(stdout);
      // Settled: 99.5 % of the particles below the rest speed (1e-4 m/s); without rolling
      // resistance a few spheres can roll on for a long time.
      if (d.at_rest >= 0.995 * d.particles || d.time > max_time) break;
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto s = sim.snapshot();
    double top = 0.0, volume = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      top = std::max(top, s.position[i].z() + s.radius[i]);
      volume += 4.0 / 3.0 * M_PI * std::pow(s.radius[i], 3);
    }
    std::filesystem::create_directories(out);
    std::ofstream csv(out + "/particles.csv");
    csv << "x,y,z,r\n";
    csv.precision(10);
    for (std::size_t i = 0; i < s.size(); ++i)
      csv << s.position[i].x() << ',' << s.position[i].y() << ',' << s.position[i].z() << ',' << s.radius[i] << '\n';
    std::ofstream js(out + "/summary.json");
    js.precision(8);
    js << "{\n  \"particles\": " << s.size() << ",\n  \"removed\": " << d.removed << ",\n  \"simulated_time\": " << d.time
       << ",\n  \"steps\": " << d.step << ",\n  \"time_step\": " << sim.time_step() << ",\n  \"wall_time\": " << wall
       << ",\n  \"bed_top\": " << top << ",\n  \"mean_packing_fraction_below_top\": " << volume / (side * side * top)
       << ",\n  \"coordination_number\": " << d.coordination_number << ",\n  \"max_relative_overlap\": "
       << d.max_relative_overlap << ",\n  \"dissipated_work\": " << d.dissipated_work << "\n}\n";
    std::printf("settled in %.1f s wall time (%.0f ns per particle-step); bed top %.1f um, packing below top %.3f\n",
                wall, 1e9 * wall / (double(d.step) * double(s.size())), top * 1e6, volume / (side * side * top));
    std::printf("wrote %s/particles.csv and %s/summary.json\n", out.c_str(), out.c_str());
  } catch (const recoat::InvalidScene& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 2;
  } catch (const recoat::UnstableRun& e) {
    std::fprintf(stderr, "%s\n", e.what());
    return 3;
  }
  return 0;
}
