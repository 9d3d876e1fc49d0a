#pragma once
// Particle-size sampling and initial placement (docs/model.md section 9).
#include <cstdint>
#include <vector>

#include "recoat/scene.hpp"

namespace recoat {

// Log-normal particle diameters: ln d ~ N(ln median, sigma^2), truncated to [d_min, d_max] by
// rejection (clamp = true instead clamps, as 4C does). Defaults are docs/model.md's fit A.
struct SizeDistribution {
  double median_diameter = 34e-6;  // [m]
  double sigma = 0.3076;           // [-] standard deviation of ln d
  double min_diameter = 20e-6;     // [m]
  double max_diameter = 44e-6;     // [m]
  bool clamp = false;
};

// Deterministic for a given seed on every platform (own normal deviates, not std::normal_distribution).
std::vector<double> sample_radii(const SizeDistribution& psd, std::size_t count, std::uint64_t seed);

// Places spheres of the given radii on a Cartesian grid of pitch 2*max_radius*(1+gap_fraction)
// filling [lo, hi] layer by layer from the bottom (z), x fastest. Each sphere is shifted at random
// within the free space of its grid cell (jitter = 0: centred, 1: anywhere it fits), which keeps
// the spheres from falling as aligned columns. Returns fewer particles if the box is too small.
// Ids are 0..n-1, velocities zero.
std::vector<Particle> place_on_grid(const std::vector<double>& radii, const Vec3& lo, const Vec3& hi,
                                    double gap_fraction = 0.05, double jitter = 0.0, std::uint64_t seed = 0);

}  // namespace recoat
