// Volume of a sphere inside an axis-aligned box. Slices at height z are discs of radius
// rho(z) = sqrt(r^2 - z^2); the disc-rectangle area has a closed form (integrate the chord
// length, whose antiderivative is (x s + rho^2 asin(x/rho))/2, between the x where the chord
// ends switch between rectangle edge and circle). The z integral is Gauss-Legendre on the
// segments between the heights where a slice circle touches an edge line or passes a corner, the
// only places where the area is not smooth (about 1e-9 relative, checked against closed forms).
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "recoat/layer_metrics.hpp"

namespace recoat {
namespace {

constexpr int kNodes = 20;

struct GaussLegendre {
  std::array<double, kNodes> x{}, w{};
  GaussLegendre() {  // Newton iteration on P_n from the Chebyshev guess
    for (int i = 0; i < kNodes; ++i) {
      double z = std::cos(std::numbers::pi * (i + 0.75) / (kNodes + 0.5)), dp = 0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = z;
        for (int k = 2; k <= kNodes; ++k) {
          const double p2 = ((2.0 * k - 1) * z * p1 - (k - 1.0) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = kNodes * (z * p1 - p0) / (z * z - 1);
        const double dz = p1 / dp;
        z -= dz;
        if (std::abs(dz) < 1e-16) break;
      }
      x[i] = z;
      w[i] = 2.0 / ((1 - z * z) * dp * dp);
    }
  }
};

const GaussLegendre& gauss() {
  static const GaussLegendre g;
  return g;
}

// Area of the disc of radius rho centred at the origin inside [a0, a1] x [b0, b1].
double disc_rectangle_area(double rho, double a0, double a1, double b0, double b1) {
  const double xl = std::max(a0, -rho), xr = std::min(a1, rho);
  if (xl >= xr || b0 >= b1 || rho <= 0) return 0.0;
  const double r2 = rho * rho;
  auto s = [&](double x) { return std::sqrt(std::max(0.0, r2 - x * x)); };
  auto S = [&](double x) { return 0.5 * (x * s(x) + r2 * std::asin(std::clamp(x / rho, -1.0, 1.0))); };
  double cut[6];
  int m = 0;
  cut[m++] = xl;
  cut[m++] = xr;
  for (double b : {b0, b1})
    if (std::abs(b) < rho) {
      const double x = std::sqrt(r2 - b * b);
      for (double c : {-x, x})
        if (c > xl && c < xr) cut[m++] = c;
    }
  for (int k = 1; k < m; ++k)  // insertion sort of at most 6 values
    for (int q = k; q > 0 && cut[q] < cut[q - 1]; --q) std::swap(cut[q], cut[q - 1]);
  double area = 0.0;
  for (int k = 0; k + 1 < m; ++k) {
    const double l = cut[k], r = cut[k + 1];
    if (r <= l) continue;
    const double sm = s(0.5 * (l + r));
    const bool upper_is_edge = b1 < sm, lower_is_edge = b0 > -sm;
    const double upper = upper_is_edge ? b1 : sm, lower = lower_is_edge ? b0 : -sm;
    if (upper <= lower) continue;
    const double arc = S(r) - S(l);
    area += (upper_is_edge ? b1 * (r - l) : arc) - (lower_is_edge ? b0 * (r - l) : -arc);
  }
  return area;
}

}  // namespace

double sphere_box_volume(const Vec3& c, double radius, const Vec3& lo, const Vec3& hi) {
  const Vec3 a = lo - c, b = hi - c;  // box relative to the centre
  const double z0 = std::max(a.z(), -radius), z1 = std::min(b.z(), radius);
  if (z0 >= z1 || a.x() >= radius || b.x() <= -radius || a.y() >= radius || b.y() <= -radius) return 0.0;
  const double r2 = radius * radius;
  if (a.x() <= -radius && b.x() >= radius && a.y() <= -radius && b.y() >= radius)  // only z cuts: caps
    return std::numbers::pi * ((r2 * z1 - z1 * z1 * z1 / 3) - (r2 * z0 - z0 * z0 * z0 / 3));
  // Heights where the slice radius equals the distance to an edge line or to a corner.
  std::vector<double> cuts = {z0, z1};
  auto add_radius = [&](double d) {
    if (d < radius) {
      const double z = std::sqrt(r2 - d * d);
      for (double v : {-z, z})
        if (v > z0 && v < z1) cuts.push_back(v);
    }
  };
  for (double x : {a.x(), b.x()}) {
    add_radius(std::abs(x));
    for (double y : {a.y(), b.y()}) add_radius(std::hypot(x, y));
  }
  for (double y : {a.y(), b.y()}) add_radius(std::abs(y));
  std::sort(cuts.begin(), cuts.end());
  const auto& g = gauss();
  double volume = 0.0;
  // z = mid - half cos(theta), theta in [0, pi]: the area behaves like (z - z_cut)^(3/2) at a
  // segment end, which the substitution turns into a smooth function of theta.
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k) {
    const double l = cuts[k], r = cuts[k + 1], half = 0.5 * (r - l), mid = 0.5 * (r + l);
    if (half <= 0) continue;
    double sum = 0.0;
    for (int q = 0; q < kNodes; ++q) {
      const double theta = 0.5 * std::numbers::pi * (g.x[q] + 1.0);
      const double z = mid - half * std::cos(theta);
      sum += g.w[q] * std::sin(theta) *
             disc_rectangle_area(std::sqrt(std::max(0.0, r2 - z * z)), a.x(), b.x(), a.y(), b.y());
    }
    volume += half * 0.5 * std::numbers::pi * sum;
  }
  return volume;
}

double sphere_box_volume_voxels(const Vec3& c, double radius, const Vec3& lo, const Vec3& hi, double voxel) {
  // Voxels on the global grid of spacing `voxel` (centres at (i + 1/2) voxel).
  long first[3], last[3];
  for (int k = 0; k < 3; ++k) {
    const double from = std::max(lo[k], c[k] - radius), to = std::min(hi[k], c[k] + radius);
    if (from >= to) return 0.0;
    first[k] = static_cast<long>(std::ceil(from / voxel - 0.5));
    last[k] = static_cast<long>(std::floor(to / voxel - 0.5));
  }
  long count = 0;
  for (long i = first[0]; i <= last[0]; ++i)
    for (long j = first[1]; j <= last[1]; ++j)
      for (long k = first[2]; k <= last[2]; ++k) {
        const Vec3 v((i + 0.5) * voxel, (j + 0.5) * voxel, (k + 0.5) * voxel);
        if ((v - c).squaredNorm() <= radius * radius && (v.array() >= lo.array()).all() && (v.array() < hi.array()).all())
          ++count;
      }
  return count * voxel * voxel * voxel;
}

}  // namespace recoat
