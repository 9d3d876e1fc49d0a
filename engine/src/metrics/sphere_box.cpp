// Volume of a sphere inside an axis-aligned box. Slices at height z are discs of radius
// rho(z) = sqrt(r^2 - z^2); the disc-rectangle area has a closed form (integrate the chord
// length, whose antiderivative is (x s + rho^2 asin(x/rho))/2, between the x where the chord
// ends switch between rectangle edge and circle). The z integral is Gauss-Legendre on the
// segments between the heights where a slice circle touches an edge line or passes a corner, the
// only places where the area is not smooth (about 1e-9 relative, checked against closed forms).
// Every difference that would cancel for a sphere much larger than the box (r^2 - z^2, the
// asin antiderivative near the disc's edge, the cap polynomial) is written as a product or a sum
// of non-negative terms, so a 10 km sphere cutting a 100 um bin still gives a volume in
// [0, box volume] (found by the particle-CSV fuzzer).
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

// Integral of f over [l, r] with x = mid - half cos(theta), theta in [0, pi]: an integrand
// behaving like (x - end)^(1/2) or ^(3/2) at an end becomes a smooth function of theta.
template <class F>
double integrate_soft_ends(double l, double r, F f) {
  const double half = 0.5 * (r - l), mid = 0.5 * (r + l);
  if (half <= 0) return 0.0;
  const auto& g = gauss();
  double sum = 0.0;
  for (int q = 0; q < kNodes; ++q) {
    const double theta = 0.5 * std::numbers::pi * (g.x[q] + 1.0);
    sum += g.w[q] * std::sin(theta) * f(mid - half * std::cos(theta));
  }
  return half * 0.5 * std::numbers::pi * sum;
}

// sqrt(r^2 - x^2) as sqrt((r - x)(r + x)): no cancellation for x near r.
double half_chord(double r, double x) { return std::sqrt(std::max(0.0, (r - x) * (r + x))); }

// D - sin D, by its series where the subtraction would cancel.
double d_minus_sin(double d) {
  if (d >= 0.1) return d - std::sin(d);
  const double d2 = d * d;
  return d * d2 / 6 * (1 - d2 / 20 * (1 - d2 / 42 * (1 - d2 / 72 * (1 - d2 / 110))));
}

// Integral of sqrt(rho^2 - x^2) over [l, r] within [-rho, rho]. With x = rho cos(psi) it is
// rho^2/2 [(D - sin D) + 2 sin^2(M) sin D], D = psi(l) - psi(r) >= 0 and M their mean: both terms
// are non-negative, where the antiderivative's difference near x = -rho or rho loses every digit.
double chord_integral(double rho, double l, double r) {
  const double psi_l = std::atan2(half_chord(rho, l), l), psi_r = std::atan2(half_chord(rho, r), r);
  const double d = std::max(0.0, psi_l - psi_r), sm = std::sin(0.5 * (psi_l + psi_r));
  return 0.5 * rho * rho * (d_minus_sin(d) + 2 * sm * sm * std::sin(d));
}

// Area of the disc of radius rho centred at the origin inside [a0, a1] x [b0, b1]. Between the
// breakpoints the chord-length integral has a closed form; but where the disc is far larger than
// the rectangle that form is a difference of terms of size rho^2 (rounding error eps rho^2 beside
// an area of the rectangle's size), so there the local chord length is integrated instead.
double disc_rectangle_area(double rho, double a0, double a1, double b0, double b1) {
  const double xl = std::max(a0, -rho), xr = std::min(a1, rho);
  if (xl >= xr || b0 >= b1 || rho <= 0) return 0.0;
  const bool far_larger = rho > 100 * std::max(a1 - a0, b1 - b0);
  double cut[6];
  int m = 0;
  cut[m++] = xl;
  cut[m++] = xr;
  for (double b : {b0, b1})
    if (std::abs(b) < rho) {
      const double x = half_chord(rho, b);
      for (double c : {-x, x})
        if (c > xl && c < xr) cut[m++] = c;
    }
  for (int k = 1; k < m; ++k)  // insertion sort of at most 6 values
    for (int q = k; q > 0 && cut[q] < cut[q - 1]; --q) std::swap(cut[q], cut[q - 1]);
  double area = 0.0;
  for (int k = 0; k + 1 < m; ++k) {
    const double l = cut[k], r = cut[k + 1];
    if (r <= l) continue;
    const double sm = half_chord(rho, 0.5 * (l + r));
    const bool upper_is_edge = b1 < sm, lower_is_edge = b0 > -sm;
    const double upper = upper_is_edge ? b1 : sm, lower = lower_is_edge ? b0 : -sm;
    if (upper <= lower) continue;
    if (far_larger) {
      area += integrate_soft_ends(l, r, [&](double x) {
        const double s = half_chord(rho, x);
        return std::max(0.0, std::min(b1, s) - std::max(b0, -s));
      });
      continue;
    }
    const double arc = upper_is_edge && lower_is_edge ? 0.0 : chord_integral(rho, l, r);
    // A strip between an edge and the arc is positive; only rounding could make it negative.
    area += std::max(0.0, (upper_is_edge ? b1 * (r - l) : arc) - (lower_is_edge ? b0 * (r - l) : -arc));
  }
  return area;
}

// pi * integral of (r^2 - z^2) over [z0, z1] within [0, r], in u = r - z so that no term cancels.
double upper_slab_volume(double r, double z0, double z1) {
  const double u0 = r - z1, u1 = r - z0;
  return std::numbers::pi * (z1 - z0) * (r * (u0 + u1) - (u0 * u0 + u0 * u1 + u1 * u1) / 3);
}

}  // namespace

double sphere_box_volume(const Vec3& c, double radius, const Vec3& lo, const Vec3& hi) {
  const Vec3 a = lo - c, b = hi - c;  // box relative to the centre
  const double z0 = std::max(a.z(), -radius), z1 = std::min(b.z(), radius);
  if (z0 >= z1 || a.x() >= radius || b.x() <= -radius || a.y() >= radius || b.y() <= -radius) return 0.0;
  if (a.x() <= -radius && b.x() >= radius && a.y() <= -radius && b.y() >= radius) {  // only z cuts: caps
    if (z0 >= 0) return upper_slab_volume(radius, z0, z1);
    if (z1 <= 0) return upper_slab_volume(radius, -z1, -z0);
    return upper_slab_volume(radius, 0, z1) + upper_slab_volume(radius, 0, -z0);
  }
  // Heights where the slice radius equals the distance to an edge line or to a corner.
  std::vector<double> cuts = {z0, z1};
  auto add_radius = [&](double d) {
    if (d < radius) {
      const double z = half_chord(radius, d);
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
  // The slice area behaves like (z - z_cut)^(3/2) at a segment end.
  double volume = 0.0;
  for (std::size_t k = 0; k + 1 < cuts.size(); ++k)
    volume += integrate_soft_ends(cuts[k], cuts[k + 1], [&](double z) {
      return disc_rectangle_area(half_chord(radius, z), a.x(), b.x(), a.y(), b.y());
    });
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
