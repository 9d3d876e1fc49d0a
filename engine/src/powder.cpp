#include "recoat/powder.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

namespace recoat {

std::vector<double> sample_radii(const SizeDistribution& psd, std::size_t count, std::uint64_t seed) {
  if (!(psd.median_diameter > 0.0 && psd.sigma >= 0.0 && psd.min_diameter > 0.0 &&
        psd.max_diameter >= psd.min_diameter))
    throw std::invalid_argument("sample_radii: need median > 0, sigma >= 0, 0 < min_diameter <= max_diameter");
  std::mt19937_64 rng(seed);
  auto uniform = [&] { return (static_cast<double>(rng() >> 11) + 0.5) * 0x1.0p-53; };  // in (0, 1)
  const double mu = std::log(psd.median_diameter);
  std::vector<double> radii;
  radii.reserve(count);
  std::size_t attempts = 0;
  while (radii.size() < count) {
    if (++attempts > 1000 * (count + 10))
      throw std::invalid_argument("sample_radii: the truncation window [min_diameter, max_diameter] is nearly empty");
    // Box-Muller: one deviate per pair of uniforms, for simplicity and reproducibility.
    const double z = std::sqrt(-2.0 * std::log(uniform())) * std::cos(2.0 * std::numbers::pi * uniform());
    double dia = std::exp(mu + psd.sigma * z);
    if (dia < psd.min_diameter || dia > psd.max_diameter) {
      if (!psd.clamp) continue;
      dia = std::clamp(dia, psd.min_diameter, psd.max_diameter);
    }
    radii.push_back(0.5 * dia);
  }
  return radii;
}

std::vector<Particle> place_on_grid(const std::vector<double>& radii, const Vec3& lo, const Vec3& hi,
                                    double gap_fraction, double jitter, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53 - 0.5; };  // [-0.5, 0.5)
  std::vector<Particle> out;
  if (radii.empty()) return out;
  const double r_max = *std::max_element(radii.begin(), radii.end());
  const double pitch = 2.0 * r_max * (1.0 + gap_fraction);
  const Vec3 ext = hi - lo;
  const long nx = static_cast<long>(std::floor(ext[0] / pitch));
  const long ny = static_cast<long>(std::floor(ext[1] / pitch));
  const long nz = static_cast<long>(std::floor(ext[2] / pitch));
  if (nx <= 0 || ny <= 0 || nz <= 0) return out;
  for (std::size_t k = 0; k < radii.size(); ++k) {
    const long ix = static_cast<long>(k) % nx, iy = (static_cast<long>(k) / nx) % ny,
               iz = static_cast<long>(k) / (nx * ny);
    if (iz >= nz) break;
    Particle p;
    p.position = lo + pitch * Vec3(ix + 0.5, iy + 0.5, iz + 0.5);
    const double slack = jitter * (pitch - 2.0 * radii[k]);
    for (int a = 0; a < 3; ++a) p.position[a] += slack * uniform();
    p.radius = radii[k];
    p.id = k;
    out.push_back(p);
  }
  return out;
}

}  // namespace recoat
