// Layer metrics (seed paper section 3.1) on configurations with known answers, and the exact
// sphere-box volume against closed forms and against the paper's voxel integration.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "recoat/layer_metrics.hpp"

namespace recoat {
namespace {

constexpr double kPi = std::numbers::pi;

double sphere_volume(double r) { return 4.0 / 3.0 * kPi * r * r * r; }
double cap_volume(double r, double h) { return kPi * h * h * (3 * r - h) / 3; }  // cap of height h

TEST(SphereBoxVolume, ClosedFormCases) {
  const Vec3 c(1e-4, 2e-4, 3e-4);
  const double r = 17e-6, big = 1.0;
  const Vec3 all = Vec3::Constant(big);
  EXPECT_NEAR(sphere_box_volume(c, r, c - all, c + all), sphere_volume(r), 1e-12 * sphere_volume(r));
  // Halves, quarters and eighths by planes through the centre.
  EXPECT_NEAR(sphere_box_volume(c, r, c - all, c + Vec3(0, big, big)), sphere_volume(r) / 2, 1e-8 * sphere_volume(r));
  EXPECT_NEAR(sphere_box_volume(c, r, c - all, c + Vec3(0, 0, big)), sphere_volume(r) / 4, 1e-8 * sphere_volume(r));
  EXPECT_NEAR(sphere_box_volume(c, r, c - all, c), sphere_volume(r) / 8, 1e-8 * sphere_volume(r));
  // Caps, cut by a z plane (closed-form path) and by an x plane (slice integration path).
  for (double h : {0.1 * r, 0.5 * r, 1.3 * r}) {
    const double expect = cap_volume(r, h);
    EXPECT_NEAR(sphere_box_volume(c, r, c + Vec3(-big, -big, r - h), c + all), expect, 1e-8 * sphere_volume(r));
    EXPECT_NEAR(sphere_box_volume(c, r, c + Vec3(r - h, -big, -big), c + all), expect, 1e-8 * sphere_volume(r));
  }
  EXPECT_NEAR(sphere_box_volume(c, r, c + Vec3(r, -big, -big), c + all), 0.0, 1e-12 * sphere_volume(r));
}

TEST(SphereBoxVolume, ASphereFarLargerThanTheBoxCutsItAlongItsCurvedSurface) {
  // Box [0, w] x [0, w] x [0, t]; a sphere of radius R centred at (R, -w, 0) enters it through
  // the face x = 0, its surface at x = (z^2 + (y + w)^2) / (2R) to order (q / R^2). Inside:
  // w^2 t - (w t^3 + 7 w^3 t) / (6R). Differencing the asin antiderivative here lost every digit
  // (volumes 1e7 times the box's, found by the particle-CSV fuzzer).
  const double w = 1e-4;
  for (const auto& [big_r, t] : {std::pair{1.0, 1e-2}, std::pair{1e2, 0.1}, std::pair{1e4, 1.0}}) {
    // ... - (w t^5 / 5 + 14 w^3 t^3 / 9 + 31 w^5 t / 5) / (8 R^3) at the next order.
    const double expect = w * w * t - (w * t * t * t + 7 * w * w * w * t) / (6 * big_r) -
                          (w * std::pow(t, 5) / 5 + 14 * std::pow(w, 3) * std::pow(t, 3) / 9 + 31 * std::pow(w, 5) * t / 5) /
                              (8 * std::pow(big_r, 3));
    const double v = sphere_box_volume(Vec3(big_r, -w, 0), big_r, Vec3(0, 0, 0), Vec3(w, w, t));
    EXPECT_NEAR(v, expect, 1e-6 * w * w * t) << "R = " << big_r;
  }
  // Any such box: a volume in [0, box] (a box inside the sphere is all of it), to the rounding of
  // the box's corners relative to a centre R away (eps R / w, 2e-10 here).
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const double big_r = w * std::pow(10.0, 1 + 6 * u(rng)), box = w * w * w;
    const Vec3 lo(0, 0, 0), hi(w, w, w), dir = Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5).normalized();
    const Vec3 c = Vec3::Constant(w / 2) + dir * (big_r + (u(rng) - 0.5) * 2 * w);
    const double v = sphere_box_volume(c, big_r, lo, hi);
    EXPECT_GE(v, 0.0) << trial;
    EXPECT_LE(v, box * (1 + 1e-8)) << trial;
    if ((c - Vec3::Constant(w / 2)).norm() + w < big_r) {
      EXPECT_NEAR(v, box, 1e-8 * box) << trial;
    }
  }
  const double r = 1e4;  // a cap cut from the top of a huge sphere by a thin slab
  EXPECT_NEAR(sphere_box_volume(Vec3(0, 0, 0), r, Vec3(-2 * r, -2 * r, r - 1e-3), Vec3(2 * r, 2 * r, r)),
              cap_volume(r, 1e-3), 1e-9 * cap_volume(r, 1e-3));
}

TEST(SphereBoxVolume, PiecesOfAPartitionAddUpToTheSphere) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    const double r = 10e-6 + 12e-6 * (u(rng) + 1) / 2;
    const Vec3 c(u(rng) * 5e-6, u(rng) * 5e-6, u(rng) * 5e-6);
    const double cut[3] = {u(rng) * r, u(rng) * r, u(rng) * r};
    double sum = 0;
    for (int q = 0; q < 8; ++q) {  // the 8 boxes around an arbitrary inner corner
      Vec3 lo, hi;
      for (int a = 0; a < 3; ++a) {
        const bool upper = (q >> a) & 1;
        lo[a] = upper ? cut[a] : -1.0;
        hi[a] = upper ? 1.0 : cut[a];
      }
      sum += sphere_box_volume(c, r, lo, hi);
    }
    EXPECT_NEAR(sum, sphere_volume(r), 1e-8 * sphere_volume(r)) << "trial " << trial;
  }
}

TEST(SphereBoxVolume, VoxelIntegrationConvergesToTheExactVolume) {
  // Spheres of the paper's sizes cut by 100 um bin walls and a layer top.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    const double r = 10e-6 + 12e-6 * u(rng);
    const Vec3 c(100e-6 + (u(rng) - 0.5) * 2 * r, 100e-6 + (u(rng) - 0.5) * 2 * r, 130e-6 + (u(rng) - 0.5) * 2 * r);
    const Vec3 lo(0, 0, 0), hi(100e-6, 100e-6, 140e-6);
    const double exact = sphere_box_volume(c, r, lo, hi);
    EXPECT_NEAR(sphere_box_volume_voxels(c, r, lo, hi, 2.5e-6), exact, 0.03 * sphere_volume(r)) << trial;
    EXPECT_NEAR(sphere_box_volume_voxels(c, r, lo, hi, 2.5e-6 / 4), exact, 1e-3 * sphere_volume(r)) << trial;
  }
}

// Packing fraction of one 100 x 100 x 150 um bin column of a jittered random pack, by the exact
// volume and by voxel integration of the given voxel size.
std::pair<double, double> bin_packing(double voxel_size) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Vec3 lo(0, 0, 0), hi(100e-6, 100e-6, 150e-6);
  double exact = 0, voxel = 0;
  for (int k = 0; k < 5; ++k)
    for (int j = -1; j < 4; ++j)
      for (int i = -1; i < 4; ++i) {
        const double r = 10e-6 + 12e-6 * u(rng);
        const double slack = 45e-6 / 2 - r;
        const Vec3 c(i * 45e-6 + 22.5e-6 + slack * (u(rng) - 0.5), j * 45e-6 + 22.5e-6 + slack * (u(rng) - 0.5),
                     k * 45e-6 + 22.5e-6 + slack * (u(rng) - 0.5));
        exact += sphere_box_volume(c, r, lo, hi);
        voxel += sphere_box_volume_voxels(c, r, lo, hi, voxel_size);
      }
  const double bin = 100e-6 * 100e-6 * 150e-6;
  return {exact / bin, voxel / bin};
}

TEST(SphereBoxVolume, VoxelBinPackingAgreesWithExact) {
  // The paper's voxels (Delta_V = d_min/8 = 2.5 um): within 0.1 percentage points (measured 0.06,
  // i.e. 0.3 % relative); half that voxel size: within 0.1 % relative.
  const auto [exact, paper] = bin_packing(2.5e-6);
  EXPECT_GT(exact, 0.15);  // the column is filled, not empty
  EXPECT_NEAR(paper, exact, 1e-3);
  const auto [exact2, half] = bin_packing(1.25e-6);
  EXPECT_NEAR(half / exact2, 1.0, 1e-3);
}

LayerMetricsOptions small_window() {
  LayerMetricsOptions o;
  o.window = {0.0, 400e-6, 0.0, 200e-6, 0.0};
  o.nominal_thickness = 150e-6;
  o.profile_cell = 50e-6;  // one lattice sphere per profile cell: z_int is the same in every cell
  return o;
}

TEST(LayerMetrics, SimpleCubicLatticeGivesPiOverSix) {
  // Spheres of d = 50 um on a simple cubic lattice, three layers, resting on the floor.
  const double d = 50e-6, r = d / 2;
  std::vector<Vec3> c;
  std::vector<double> rad;
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 8; ++i) {
        c.emplace_back(r + i * d, r + j * d, r + k * d);
        rad.push_back(r);
      }
  const LayerMetricsOptions o = small_window();
  const LayerMetrics m = measure_layer(c, rad, o);
  // The nearest rays pass (Delta_SR/2, Delta_SR/2) off each apex.
  const double half = o.ray_spacing / 2;
  const double t = 3 * d - (r - std::sqrt(r * r - 2 * half * half));
  EXPECT_NEAR(m.layer_height, t, 1e-12);
  EXPECT_NEAR(m.layer_height_std, 0.0, 1e-12);
  EXPECT_EQ(m.surface_profile.nx, 8);
  EXPECT_EQ(m.packing_fraction.nx, 4);
  EXPECT_NEAR(m.packing_fraction_nominal.mean(), kPi / 6, 1e-8);
  EXPECT_NEAR(m.packing_fraction_nominal.stddev(), 0.0, 1e-8);
  // Over t slightly below 3d, the missing sliver of the top caps is removed from the volume.
  const double top_cap = cap_volume(r, 3 * d - t);
  const double expect_t = (96 * sphere_volume(r) - 32 * top_cap) / (t * 400e-6 * 200e-6);
  EXPECT_NEAR(m.packing_fraction.mean(), expect_t, 1e-8);
  EXPECT_NEAR(m.packing_fraction.stddev(), 0.0, 1e-8);
  ASSERT_EQ(m.sublayers.size(), 3u);
  for (const auto& s : m.sublayers) EXPECT_NEAR(s.packing_fraction, kPi / 6, 1e-8);
  EXPECT_EQ(m.empty_bin_fraction, 0.0);
  // Seen from above, each 50 um square shows its corners around the disc: 1 - pi/4 of it bare
  // (to the 2.5 um rays' sampling of the disc).
  EXPECT_NEAR(m.bare_substrate_fraction, 1 - kPi / 4, 0.005);
  EXPECT_EQ(m.particles_in_window, 96u);
}

TEST(LayerMetrics, EmptyBed) {
  const LayerMetrics m = measure_layer({}, {}, small_window());
  EXPECT_EQ(m.layer_height, 0.0);
  EXPECT_EQ(m.layer_height_std, 0.0);
  EXPECT_EQ(m.packing_fraction.mean(), 0.0);
  EXPECT_EQ(m.empty_bin_fraction, 1.0);
  EXPECT_EQ(m.bare_substrate_fraction, 1.0);
}

TEST(LayerMetrics, BareSubstrateIsTheAreaNoSphereCovers) {
  const LayerMetricsOptions o = small_window();
  const double r = 20e-6, cx = 151e-6, cy = 52e-6, ds = o.ray_spacing, area = 400e-6 * 200e-6;
  // The rays whose centres lie in the disc, counted one by one.
  const int nx = static_cast<int>(std::lround(400e-6 / ds)), ny = static_cast<int>(std::lround(200e-6 / ds));
  int inside = 0;
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      inside += std::hypot((i + 0.5) * ds - cx, (j + 0.5) * ds - cy) < r;
  const double sampled = 1 - double(inside) / (nx * ny);
  // ... which is the disc's area to within the rays on its rim.
  EXPECT_NEAR(sampled, 1 - kPi * r * r / area, 2 * kPi * r * ds / area);
  // One sphere, resting on the floor or floating above it, hides the disc of its radius.
  for (double z : {r, 100e-6})
    EXPECT_NEAR(measure_layer({Vec3(cx, cy, z)}, {r}, o).bare_substrate_fraction, sampled, 1e-12) << z;
  // Two spheres hide the union of their discs: a smaller one above the first adds nothing.
  const LayerMetrics both = measure_layer({Vec3(cx, cy, r), Vec3(cx, cy, 3 * r)}, {r, 0.5 * r}, o);
  EXPECT_NEAR(both.bare_substrate_fraction, sampled, 1e-12);
  // A sphere wholly below the floor is not on the substrate.
  EXPECT_EQ(measure_layer({Vec3(150e-6, 50e-6, -2 * r)}, {r}, o).bare_substrate_fraction, 1.0);
}

TEST(LayerMetrics, SingleSphereAndSphereOnBinCorner) {
  const LayerMetricsOptions o = small_window();
  const double r = 20e-6;
  {
    const LayerMetrics m = measure_layer({Vec3(150e-6, 50e-6, r)}, {r}, o);
    const double phi0 = sphere_volume(r) / (150e-6 * 100e-6 * 100e-6);
    EXPECT_NEAR(m.packing_fraction_nominal.value[1], phi0, 1e-9);
    EXPECT_NEAR(m.packing_fraction_nominal.mean(), phi0 / 8, 1e-9);
    EXPECT_NEAR(m.empty_bin_fraction, 7.0 / 8, 1e-12);  // one of the 4 x 2 bins holds it
    double top = 0;
    for (double z : m.surface_profile.value) top = std::max(top, z);
    EXPECT_NEAR(top, 2 * r, 0.2e-6);
  }
  {  // centred on the corner shared by bins (1,0), (2,0), (1,1), (2,1): a quarter in each
    const LayerMetrics m = measure_layer({Vec3(200e-6, 100e-6, 50e-6)}, {r}, o);
    const double quarter = sphere_volume(r) / 4 / (150e-6 * 100e-6 * 100e-6);
    for (int k : {1, 2, 5, 6}) EXPECT_NEAR(m.packing_fraction_nominal.value[k], quarter, 1e-9) << k;
  }
}

TEST(LayerMetrics, PeriodicImageAcrossY) {
  LayerMetricsOptions o = small_window();
  o.window.periodic_y = 200e-6;
  const double r = 20e-6;
  const LayerMetrics m = measure_layer({Vec3(150e-6, 195e-6, r)}, {r}, o);
  double total = 0;
  for (double phi : m.packing_fraction_nominal.value) total += phi * 150e-6 * 100e-6 * 100e-6;
  EXPECT_NEAR(total, sphere_volume(r), 1e-8 * sphere_volume(r));
  EXPECT_GT(m.packing_fraction_nominal.value[1], 0.0);  // bin (1, 0) receives the image
}

TEST(LayerMetrics, WindowMustHoldWholeBins) {
  LayerMetricsOptions o = small_window();
  o.bin_size = 130e-6;
  EXPECT_THROW(measure_layer({}, {}, o), std::invalid_argument);
  o = small_window();
  o.ray_spacing = 100e-6;  // divides the window, but a 50 um profile cell would hold no ray
  EXPECT_THROW(measure_layer({}, {}, o), std::invalid_argument);
}

// z_int by brute force: every ray against every sphere, each ray in the cell of its centre.
std::vector<double> profile_by_brute_force(const std::vector<Vec3>& c, const std::vector<double>& r,
                                           const LayerMetricsOptions& o) {
  const double lx = o.window.x1 - o.window.x0, ly = o.window.y1 - o.window.y0;
  const int rx = static_cast<int>(std::lround(lx / o.ray_spacing)), ry = static_cast<int>(std::lround(ly / o.ray_spacing));
  const int px = static_cast<int>(std::lround(lx / o.profile_cell)), py = static_cast<int>(std::lround(ly / o.profile_cell));
  std::vector<double> cell(static_cast<std::size_t>(px * py), 0.0);
  for (int j = 0; j < ry; ++j)
    for (int i = 0; i < rx; ++i) {
      const double x = o.window.x0 + (i + 0.5) * o.ray_spacing, y = o.window.y0 + (j + 0.5) * o.ray_spacing;
      double top = o.floor_z;
      for (std::size_t s = 0; s < c.size(); ++s) {
        const double h2 = r[s] * r[s] - (x - c[s].x()) * (x - c[s].x()) - (y - c[s].y()) * (y - c[s].y());
        if (h2 >= 0) top = std::max(top, c[s].z() + std::sqrt(h2));
      }
      const int ci = static_cast<int>((x - o.window.x0) / o.profile_cell), cj = static_cast<int>((y - o.window.y0) / o.profile_cell);
      double& v = cell[static_cast<std::size_t>(ci + px * cj)];
      v = std::max(v, top - o.floor_z);
    }
  return cell;
}

TEST(LayerMetrics, RaysThatDoNotTileTheProfileCellsEachCountInTheCellOfTheirCentre) {
  // 20 um rays in 50 um cells (2.5 rays per cell): this once indexed past the profile's end.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Vec3> c;
  std::vector<double> r;
  for (int n = 0; n < 120; ++n) {
    c.emplace_back(400e-6 * u(rng), 200e-6 * u(rng), 120e-6 * u(rng));
    r.push_back(10e-6 + 12e-6 * u(rng));
  }
  for (const auto& [ray, cell] : {std::pair{20e-6, 50e-6}, std::pair{2.5e-6, 50e-6}, std::pair{12.5e-6, 100e-6},
                                  std::pair{50e-6, 50e-6}, std::pair{20e-6, 200e-6}}) {
    LayerMetricsOptions o = small_window();
    o.ray_spacing = ray;
    o.profile_cell = cell;
    const LayerMetrics m = measure_layer(c, r, o);
    const std::vector<double> expected = profile_by_brute_force(c, r, o);
    ASSERT_EQ(m.surface_profile.value.size(), expected.size());
    for (std::size_t k = 0; k < expected.size(); ++k)
      EXPECT_NEAR(m.surface_profile.value[k], expected[k], 1e-15) << "ray " << ray << " cell " << cell << " k " << k;
  }
}

}  // namespace
}  // namespace recoat
