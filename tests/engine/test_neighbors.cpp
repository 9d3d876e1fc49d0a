// The cell-grid Verlet lists hold exactly the pairs an independent all-pairs search finds
// (minimum image across periodic boundaries), and contact history survives rebuilds.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "scenes.hpp"

namespace recoat::test {
namespace {

using PairSet = std::vector<std::pair<std::uint64_t, std::uint64_t>>;

// Independent reference: every pair with |x_j - x_i| < R_i + R_j + extra, nearest image.
PairSet all_pairs(const Scene& s, double extra) {
  PairSet out;
  const Vec3 ext = s.domain.hi - s.domain.lo;
  for (std::size_t i = 0; i < s.particles.size(); ++i)
    for (std::size_t j = i + 1; j < s.particles.size(); ++j) {
      Vec3 d = s.particles[j].position - s.particles[i].position;
      for (int a = 0; a < 3; ++a)
        if (s.domain.periodic[a]) d[a] -= ext[a] * std::round(d[a] / ext[a]);
      if (d.norm() < s.particles[i].radius + s.particles[j].radius + extra) {
        const auto a = s.particles[i].id, b = s.particles[j].id;
        out.emplace_back(std::min(a, b), std::max(a, b));
      }
    }
  std::sort(out.begin(), out.end());
  return out;
}

struct Case {
  bool px, py, pz;
  double side;
  std::size_t count;
};

class NeighborLists : public ::testing::TestWithParam<Case> {};

TEST_P(NeighborLists, CellGridEqualsBruteForceAndIndependentSearch) {
  const Case c = GetParam();
  for (std::uint64_t seed : {1, 2, 3}) {
    Scene s;
    s.domain = periodic_box(c.side, c.px, c.py, c.pz);
    s.gravity = Vec3::Zero();
    s.particles = random_gas(s.domain, c.count, 10e-6, 22e-6, 0.0, 0.0, seed);
    SimulationOptions grid, brute;
    grid.skin = brute.skin = 4e-6;
    brute.neighbor_search = NeighborSearch::brute_force;
    const PairSet expect = all_pairs(s, 4e-6);
    ASSERT_GT(expect.size(), c.count / 3);
    EXPECT_EQ(Simulation(s, grid).neighbor_pairs(), expect) << "seed " << seed;
    EXPECT_EQ(Simulation(s, brute).neighbor_pairs(), expect) << "seed " << seed;
  }
}

INSTANTIATE_TEST_SUITE_P(Periodicity, NeighborLists,
                         ::testing::Values(Case{false, false, false, 250e-6, 300}, Case{false, true, false, 250e-6, 300},
                                           Case{true, true, false, 250e-6, 300}, Case{true, true, true, 250e-6, 300},
                                           Case{true, true, true, 100e-6, 30}),  // 2 cells per axis
                         [](const ::testing::TestParamInfo<Case>& i) {
                           const Case& c = i.param;
                           return std::string(c.px ? "X" : "") + (c.py ? "Y" : "") + (c.pz ? "Z" : "") + "periodic" +
                                  std::to_string(static_cast<int>(c.side * 1e6)) + "um";
                         });

TEST(NeighborLists, AdhesionReachWidensTheList) {
  Scene s;
  s.domain = periodic_box(300e-6, true, true, false);
  s.gravity = Vec3::Zero();
  s.interactions[0].adhesion.surface_energy = 0.25e-4;  // g* = 145.7 nm (docs/model.md table)
  s.particles = random_gas(s.domain, 200, 10e-6, 22e-6, 0.0, 0.0, 5);
  SimulationOptions o;
  o.skin = 1e-6;
  const double gstar = std::sqrt(40e-20 / (24 * M_PI * 0.25e-4)) / std::sqrt(0.01);
  EXPECT_EQ(Simulation(s, o).neighbor_pairs(), all_pairs(s, 1e-6 + gstar));
}

// A frictional, rolling-resistant, adhesive heap settling under gravity, run with the default
// skin and with a tiny skin that forces a rebuild (and re-sort) nearly every step. If history
// were lost on rebuild, the tangential springs would restart from zero and the runs would part.
TEST(NeighborLists, ContactHistorySurvivesRebuilds) {
  auto run = [](double skin, bool sort) {
    Scene s;
    s.domain = periodic_box(200e-6, true, true, false);
    s.domain.hi.z() = 400e-6;
    ContactLaw law;
    law.adhesion.surface_energy = 1e-4;
    law.rolling.law = RollingLaw::spring;
    law.rolling.friction = 0.1;
    s.interactions = {law};
    s.walls.push_back(floor_plane(0.0));
    s.particles = random_gas(s.domain, 150, 10e-6, 20e-6, 0.0, 0.0, 3);
    SimulationOptions o;
    o.skin = skin;
    o.sort_particles = sort;
    Simulation sim(s, o);
    sim.run(3000);
    return std::pair{sim.snapshot(), sim.diagnostics()};
  };
  const auto [a, da] = run(5e-6, true);
  const auto [b, db] = run(2e-8, false);
  ASSERT_GT(db.neighbor_rebuilds, 10 * da.neighbor_rebuilds);
  ASSERT_GT(da.contacts_particle, 50u);
  double worst = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    Vec3 d = a.position[i] - b.position[i];
    for (int k = 0; k < 2; ++k) d[k] -= 200e-6 * std::round(d[k] / 200e-6);  // wrapped at other times
    worst = std::max(worst, d.norm());
  }
  EXPECT_LT(worst, 1e-12) << "largest position difference [m]";
  EXPECT_NEAR(da.potential_elastic, db.potential_elastic, 1e-6 * da.potential_elastic);
}

// The same in a wide box periodic in x and y, the particles falling from its full height: the
// storage is first sorted along z (they span the most cells there), then, once they lie on the
// floor, along periodic x, whose wrap pairs belong to the last slab. History must survive the
// switch and the change of pair owners, on 1 and 2 threads.
TEST(NeighborLists, ContactHistorySurvivesAChangeOfSortAxis) {
  auto run = [](double skin, bool sort, int threads) {
    Scene s;
    s.domain = periodic_box(250e-6, true, true, false);
    s.domain.hi.x() = 750e-6;
    s.domain.hi.z() = 750e-6;
    s.walls.push_back(floor_plane(0.0));
    s.particles = random_gas(s.domain, 300, 10e-6, 20e-6, 0.0, 0.0, 4);
    SimulationOptions o;
    o.skin = skin;
    o.sort_particles = sort;
    o.threads = threads;
    Simulation sim(s, o);
    sim.run(3000);  // the axis changes near step 2,300; round-off grows 20x per 500 steps after 3,000
    return std::pair{sim.snapshot(), sim.diagnostics()};
  };
  const auto [a, da] = run(5e-6, true, 1);
  const auto [b, db] = run(2e-8, false, 1);
  const auto [c, dc] = run(5e-6, true, 2);
  ASSERT_GT(da.contacts_particle, 50u);
  auto worst = [](const ParticleSnapshot& p, const ParticleSnapshot& q) {
    double m = 0.0;
    for (std::size_t i = 0; i < p.size(); ++i) {
      Vec3 d = p.position[i] - q.position[i];
      d.x() -= 750e-6 * std::round(d.x() / 750e-6);
      d.y() -= 250e-6 * std::round(d.y() / 250e-6);
      m = std::max(m, d.norm());
    }
    return m;
  };
  EXPECT_LT(worst(a, b), 1e-12) << "sorted against unsorted, largest position difference [m]";
  EXPECT_LT(worst(a, c), 1e-12) << "1 against 2 threads, largest position difference [m]";
}

}  // namespace
}  // namespace recoat::test
