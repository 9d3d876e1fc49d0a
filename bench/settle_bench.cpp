// Settling throughput benchmark (engine issue): N log-normal particles (model.md section 9,
// fit A) start on a jittered Cartesian grid about ten layers high in a box periodic in x and y,
// and settle onto a substrate under gravity, with gamma = 0 and gamma = gamma_0 = 1e-4 J/m^2.
// Nothing is skipped. Prints one JSON object per run: particle-steps per second and ns per
// particle-step (a particle-step is one particle advanced by one time step).
//
//   settle_bench [--particles 5000,20000] [--threads 1,2] [--steps 4000] [--gamma 0,1e-4] [--skin m]
//                [--warmup STEPS] [--repeat R]
// --warmup runs that many steps untimed first (e.g. to time the settled bed only); --repeat times
// R blocks of --steps and reports the fastest and the median block (this machine is noisy).
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "recoat/powder.hpp"
#include "recoat/simulation.hpp"

namespace {

template <class T>
std::vector<T> parse_list(const std::string& s) {
  std::vector<T> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) out.push_back(static_cast<T>(std::stod(item)));
  return out;
}

recoat::Scene settling_scene(std::size_t n, double gamma, std::uint64_t seed) {
  const double pitch = 2.0 * 22e-6 * 1.05;
  const double side = pitch * std::ceil(std::sqrt(n / 10.0));  // about ten layers
  const double height = pitch * (std::ceil(n / std::pow(std::floor(side / pitch), 2)) + 1);
  recoat::Scene s;
  s.domain.lo = {0, 0, -1e-4};
  s.domain.hi = {side, side, height + 1e-4};
  s.domain.periodic[0] = s.domain.periodic[1] = true;
  s.particles = recoat::place_on_grid(recoat::sample_radii({}, n, seed), {0, 0, 0}, {side, side, height}, 0.05, 1.0, seed);
  auto& law = s.interactions[0];
  law.adhesion.surface_energy = gamma;
  law.normal.stiffness = 0.05 * std::max(1.0, gamma / 1e-4);
  s.walls.push_back({"substrate", recoat::Plane{{0, 0, 0}, {0, 0, 1}}, {0, 0, 0}, 0});
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::size_t> sizes = {5000, 20000};
  std::vector<int> threads = {1, 2};
  std::vector<double> gammas = {0.0, 1e-4};
  std::uint64_t steps = 4000;
  double skin = 0.0;
  std::uint64_t warmup = 0;
  int repeat = 1;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string k = argv[a], v = argv[a + 1];
    if (k == "--particles") sizes = parse_list<std::size_t>(v);
    else if (k == "--threads") threads = parse_list<int>(v);
    else if (k == "--gamma") gammas = parse_list<double>(v);
    else if (k == "--steps") steps = std::stoull(v);
    else if (k == "--skin") skin = std::stod(v);
    else if (k == "--warmup") warmup = std::stoull(v);
    else if (k == "--repeat") repeat = std::stoi(v);
    else { std::fprintf(stderr, "unknown option %s\n", k.c_str()); return 2; }
  }
  std::printf("[\n");
  bool first = true;
  for (std::size_t n : sizes)
    for (double gamma : gammas)
      for (int t : threads) {
        recoat::SimulationOptions o;
        o.threads = t;
        o.skin = skin;
        recoat::Simulation sim(settling_scene(n, gamma, 1), o);
        sim.run(warmup);
        std::vector<double> walls;
        for (int r = 0; r < repeat; ++r) {
          const auto t0 = std::chrono::steady_clock::now();
          sim.run(steps);
          walls.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
        std::sort(walls.begin(), walls.end());
        const double wall = walls.front(), median = walls[walls.size() / 2];
        const auto d = sim.diagnostics();
        const double ps = double(steps) * double(sim.particle_count());
        std::printf("%s  {\"scene\": \"settle\", \"particles\": %zu, \"surface_energy\": %g, \"threads\": %d, "
                    "\"warmup_steps\": %llu, \"steps\": %llu, \"repeat\": %d, \"time_step\": %.4g, \"wall_time\": %.3f, "
                    "\"particle_steps_per_second\": %.4g, \"ns_per_particle_step\": %.2f, "
                    "\"ns_per_particle_step_median\": %.2f, \"neighbor_rebuilds\": %llu, \"coordination_number\": %.3f, \"pairs_per_particle\": %.2f, "
                    "\"peak_relative_overlap\": %.4f}",
                    first ? "" : ",\n", sim.particle_count(), gamma, t, static_cast<unsigned long long>(warmup),
                    static_cast<unsigned long long>(steps), repeat, sim.time_step(), wall, ps / wall, 1e9 * wall / ps,
                    1e9 * median / ps, static_cast<unsigned long long>(d.neighbor_rebuilds), d.coordination_number,
                    double(sim.neighbor_pairs().size()) / double(sim.particle_count()),
                    d.peak_relative_overlap);
        std::fflush(stdout);
        first = false;
      }
  std::printf("\n]\n");
  return 0;
}
