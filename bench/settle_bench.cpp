// Settling throughput benchmark (engine issue): N log-normal particles (docs/model.md section 9,
// fit A) start on a jittered Cartesian grid about ten layers high in a box periodic in x and y,
// and settle onto a substrate under gravity, with gamma = 0 and gamma = gamma_0 = 1e-4 J/m^2.
// Nothing is skipped. Prints one JSON object per run: particle-steps per second and ns per
// particle-step (a particle-step is one particle advanced by one time step).
//
//   settle_bench [--particles 5000,20000] [--threads 1,2] [--steps 4000] [--gamma 0,1e-4] [--skin m]
//                [--warmup STEPS] [--repeat R] [--sleep 0|1] [--sort 0|1] [--cutoff 0|1]
//                [--slip 4c|cs] [--write-lammps DATA_FILE] [--write-final CSV]
//                [--spread SETTLED_CSV [--blade-gap m] [--blade-speed m/s]] [--adhesion-kernel 0|1]
// --sleep switches sleeping particles on, --sort 0 the cell-order re-sort off, --cutoff 0 the
// normal tension cut-off off and --slip cs the Cundall-Strack slip rule on (as in LAMMPS'
// hooke + linear_history); --write-lammps writes the initial particles as a LAMMPS data file
// (atom_style sphere) of the first scene; --write-final the settled bed (x,y,z,r) of the last.
// Every run also reports the settled bed's height (twice the volume-weighted mean centre
// height) and its packing fraction (particle volume over side^2 x height), for comparisons.
// --warmup runs that many steps untimed first (e.g. to time the settled bed only); --repeat times
// R blocks of --steps and reports the fastest and the median block (this machine is noisy).
// phase_seconds splits the timed blocks' wall time by part of the step (Simulation::phase_times).
// --adhesion-kernel 1 runs the adhesion code at gamma = 0 too (it adds zero): what compiling it
// out saves (SimulationOptions::skip_inactive_adhesion).
// --spread CSV (a bed written by --write-final, same --particles) times spreading instead: a
// blade box spanning y, lower edge --blade-gap (60 um) above the substrate, crosses the bed
// along x at --blade-speed (0.01 m/s); gamma 0; --write-lammps then writes that scene.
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

struct Toggles {
  bool cutoff = true;
  recoat::SlipHistory slip = recoat::SlipHistory::skip_after_slip;
};

recoat::Scene settling_scene(std::size_t n, double gamma, std::uint64_t seed, const Toggles& tg) {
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
  law.normal.tension_cutoff = tg.cutoff;
  law.tangential.slip_history = tg.slip;
  s.walls.push_back({"substrate", recoat::Plane{{0, 0, 0}, {0, 0, 1}}, {0, 0, 0}, 0});
  return s;
}

struct Blade {
  double gap = 60e-6;           // lower edge above the substrate [m]
  double speed = 0.01;          // [m/s] along +x
  double x0_fraction = 0.1;     // trailing face at this fraction of the box side at t = 0
  double thickness = 200e-6;    // along x [m]
};

// The spreading scene: the settled bed of settle_bench --write-final in the same box, and a
// blade (a solid box spanning y, from `gap` to the top of the domain) crossing it along x;
// particles the blade's initial volume would hold are left out.
recoat::Scene spreading_scene(std::size_t n, const std::string& settled_csv, const Blade& b, const Toggles& tg) {
  recoat::Scene s = settling_scene(n, 0.0, 1, tg);
  s.particles.clear();
  const double side = s.domain.hi.x() - s.domain.lo.x();
  recoat::Box box;
  box.lo = {b.x0_fraction * side, s.domain.lo.y() - 1e-3, b.gap};
  box.hi = {b.x0_fraction * side + b.thickness, s.domain.hi.y() + 1e-3, s.domain.hi.z()};
  FILE* f = std::fopen(settled_csv.c_str(), "r");
  if (!f) throw std::runtime_error("cannot read " + settled_csv);
  char line[256];
  if (!std::fgets(line, sizeof line, f)) throw std::runtime_error(settled_csv + ": empty");
  double x, y, z, r;
  while (std::fscanf(f, "%lf,%lf,%lf,%lf", &x, &y, &z, &r) == 4) {
    const recoat::Vec3 c(x, y, z);
    if ((c.cwiseMax(box.lo).cwiseMin(box.hi) - c).norm() < r) continue;
    recoat::Particle q;
    q.position = c;
    q.radius = r;
    q.id = s.particles.size();
    s.particles.push_back(q);
  }
  std::fclose(f);
  s.walls.push_back({"blade", box, {b.speed, 0, 0}, 0});
  return s;
}

void write_lammps_data(const std::string& file, const recoat::Scene& s) {
  FILE* f = std::fopen(file.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + file);
  std::fprintf(f, "recoat settle_bench scene (SI units, atom_style sphere)\n\n%zu atoms\n1 atom types\n\n",
               s.particles.size());
  std::fprintf(f, "%.10g %.10g xlo xhi\n%.10g %.10g ylo yhi\n%.10g %.10g zlo zhi\n\nAtoms # sphere\n\n",
               s.domain.lo.x(), s.domain.hi.x(), s.domain.lo.y(), s.domain.hi.y(), s.domain.lo.z(), s.domain.hi.z());
  for (const auto& p : s.particles)
    std::fprintf(f, "%llu 1 %.10g %.10g %.10g %.10g %.10g\n", static_cast<unsigned long long>(p.id + 1), 2 * p.radius,
                 s.materials[0].density, p.position.x(), p.position.y(), p.position.z());
  std::fclose(f);
}

struct Bed {
  double height = 0, packing_fraction = 0;
};
Bed bed_of(const recoat::ParticleSnapshot& p, double side) {
  double vol = 0, vz = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const double v = 4.0 / 3.0 * M_PI * std::pow(p.radius[i], 3);
    vol += v;
    vz += v * p.position[i].z();
  }
  Bed b;
  b.height = 2 * vz / vol;
  b.packing_fraction = vol / (side * side * b.height);
  return b;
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
  bool sleep = false, sort = true, adhesion_kernel = false;
  Toggles tg;
  std::string lammps_file, final_file, spread_file;
  Blade blade;
  for (int a = 1; a + 1 < argc; a += 2) {
    const std::string k = argv[a], v = argv[a + 1];
    if (k == "--particles") sizes = parse_list<std::size_t>(v);
    else if (k == "--threads") threads = parse_list<int>(v);
    else if (k == "--gamma") gammas = parse_list<double>(v);
    else if (k == "--steps") steps = std::stoull(v);
    else if (k == "--skin") skin = std::stod(v);
    else if (k == "--warmup") warmup = std::stoull(v);
    else if (k == "--repeat") repeat = std::stoi(v);
    else if (k == "--sleep") sleep = v == "1";
    else if (k == "--sort") sort = v != "0";
    else if (k == "--adhesion-kernel") adhesion_kernel = v == "1";
    else if (k == "--cutoff") tg.cutoff = v != "0";
    else if (k == "--slip") tg.slip = v == "cs" ? recoat::SlipHistory::always_increment : recoat::SlipHistory::skip_after_slip;
    else if (k == "--write-lammps") lammps_file = v;
    else if (k == "--write-final") final_file = v;
    else if (k == "--spread") spread_file = v;
    else if (k == "--blade-gap") blade.gap = std::stod(v);
    else if (k == "--blade-speed") blade.speed = std::stod(v);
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
        o.sleep.enabled = sleep;
        o.sort_particles = sort;
        o.skip_inactive_adhesion = !adhesion_kernel;
        if (!spread_file.empty() && gamma != 0.0) {
          std::fprintf(stderr, "--spread: gamma 0 only (the settled bed file is non-adhesive)\n");
          return 2;
        }
        const recoat::Scene scene =
            spread_file.empty() ? settling_scene(n, gamma, 1, tg) : spreading_scene(n, spread_file, blade, tg);
        if (!lammps_file.empty()) {
          write_lammps_data(lammps_file, scene);
          lammps_file.clear();
        }
        recoat::Simulation sim(scene, o);
        sim.run(warmup);
        const recoat::PhaseTimes ph0 = sim.phase_times();
        std::vector<double> walls;
        for (int r = 0; r < repeat; ++r) {
          const auto t0 = std::chrono::steady_clock::now();
          sim.run(steps);
          walls.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
        }
        std::sort(walls.begin(), walls.end());
        const double wall = walls.front(), median = walls[walls.size() / 2];
        const recoat::PhaseTimes ph1 = sim.phase_times();
        const auto d = sim.diagnostics();
        const recoat::ParticleSnapshot snap = sim.snapshot();
        const Bed bed = bed_of(snap, scene.domain.hi.x() - scene.domain.lo.x());
        if (!final_file.empty()) {
          FILE* f = std::fopen(final_file.c_str(), "w");
          std::fprintf(f, "x,y,z,r\n");
          for (std::size_t i = 0; i < snap.size(); ++i)
            std::fprintf(f, "%.10g,%.10g,%.10g,%.10g\n", snap.position[i].x(), snap.position[i].y(), snap.position[i].z(), snap.radius[i]);
          std::fclose(f);
        }
        const double ps = double(steps) * double(sim.particle_count());
        std::printf("%s  {\"scene\": \"%s\", \"particles\": %zu, \"surface_energy\": %g, \"threads\": %d, "
                    "\"warmup_steps\": %llu, \"steps\": %llu, \"repeat\": %d, \"time_step\": %.4g, \"wall_time\": %.3f, "
                    "\"particle_steps_per_second\": %.4g, \"ns_per_particle_step\": %.2f, "
                    "\"ns_per_particle_step_median\": %.2f, \"neighbor_rebuilds\": %llu, \"coordination_number\": %.3f, \"pairs_per_particle\": %.2f, "
                    "\"peak_relative_overlap\": %.4f, \"sleep\": %s, \"sort\": %s, \"tension_cutoff\": %s, \"slip\": \"%s\", "
                    "\"adhesion_kernel\": %s, \"asleep\": %llu, \"bed_height\": %.6g, \"bed_packing_fraction\": %.5f, "
                    "\"phase_seconds\": {\"integrate\": %.3f, \"neighbor_build\": %.3f, \"forces\": %.3f, \"checks\": %.3f}}",
                    first ? "" : ",\n", spread_file.empty() ? "settle" : "spread", sim.particle_count(), gamma, t, static_cast<unsigned long long>(warmup),
                    static_cast<unsigned long long>(steps), repeat, sim.time_step(), wall, ps / wall, 1e9 * wall / ps,
                    1e9 * median / ps, static_cast<unsigned long long>(d.neighbor_rebuilds), d.coordination_number,
                    double(sim.neighbor_pairs().size()) / double(sim.particle_count()),
                    d.peak_relative_overlap, sleep ? "true" : "false", sort ? "true" : "false", tg.cutoff ? "true" : "false",
                    tg.slip == recoat::SlipHistory::always_increment ? "cs" : "4c",
                    adhesion_kernel || gamma > 0 ? "true" : "false", static_cast<unsigned long long>(d.asleep),
                    bed.height, bed.packing_fraction, ph1.integrate - ph0.integrate,
                    ph1.neighbor_build - ph0.neighbor_build, ph1.forces - ph0.forces, ph1.checks - ph0.checks);
        std::fflush(stdout);
        first = false;
      }
  std::printf("\n]\n");
  return 0;
}
