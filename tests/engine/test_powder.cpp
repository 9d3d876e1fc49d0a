// Size sampling (docs/model.md section 9, fit A): ln d ~ N(ln 34 um, 0.3076^2) truncated to
// [20, 44] um by rejection. Expected moments are computed here from the normal CDF.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "recoat/powder.hpp"

namespace recoat {
namespace {

double cdf(double d) { return 0.5 * std::erfc(-(std::log(d / 34e-6) / 0.3076) / std::sqrt(2.0)); }

TEST(Powder, TruncatedLogNormalQuantilesAndBounds) {
  const auto r = sample_radii({}, 40000, 42);
  ASSERT_EQ(r.size(), 40000u);
  EXPECT_GE(*std::min_element(r.begin(), r.end()), 10e-6);
  EXPECT_LE(*std::max_element(r.begin(), r.end()), 22e-6);
  // The truncated median solves F(d) = F(20) + (F(44) - F(20)) / 2.
  const double target = 0.5 * (cdf(20e-6) + cdf(44e-6));
  double lo = 20e-6, hi = 44e-6;
  for (int i = 0; i < 100; ++i) (cdf(0.5 * (lo + hi)) < target ? lo : hi) = 0.5 * (lo + hi);
  std::vector<double> d(r.size());
  std::transform(r.begin(), r.end(), d.begin(), [](double x) { return 2 * x; });
  std::nth_element(d.begin(), d.begin() + d.size() / 2, d.end());
  // Stochastic (seeded): the sampling error of the median at n = 40000 is ~0.05 um.
  EXPECT_NEAR(d[d.size() / 2], 0.5 * (lo + hi), 0.3e-6);
  double mean = 0;
  for (double x : d) mean += x / d.size();
  EXPECT_NEAR(mean, 32.08e-6, 0.2e-6);  // docs/model.md: number mean after truncation, fit A
}

TEST(Powder, SeedDeterminesTheSample) {
  EXPECT_EQ(sample_radii({}, 100, 5), sample_radii({}, 100, 5));
  EXPECT_NE(sample_radii({}, 100, 5), sample_radii({}, 100, 6));
}

TEST(Powder, ClampPilesUpAtTheBounds) {
  SizeDistribution psd;
  psd.clamp = true;
  const auto r = sample_radii(psd, 20000, 1);
  const auto at_max = std::count(r.begin(), r.end(), 22e-6);
  EXPECT_NEAR(double(at_max) / r.size(), 0.201, 0.015);  // docs/model.md: 20.1 % above 44 um for fit A
}

TEST(Powder, GridPlacementKeepsSpheresApartAndInside) {
  const auto r = sample_radii({}, 500, 3);
  const auto p = place_on_grid(r, Vec3(0, 0, 0), Vec3(5e-4, 5e-4, 5e-4), 0.05, 1.0, 9);
  ASSERT_EQ(p.size(), 500u);
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_GE(p[i].position[a] - p[i].radius, 0.0);
      EXPECT_LE(p[i].position[a] + p[i].radius, 5e-4);
    }
    for (std::size_t j = i + 1; j < p.size(); ++j)
      EXPECT_GT((p[i].position - p[j].position).norm(), p[i].radius + p[j].radius);
  }
}

}  // namespace
}  // namespace recoat
