// Surface profile and packing-fraction fields of a powder layer (seed paper section 3.1).
#include "recoat/layer_metrics.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace recoat {
namespace {

// Number of cells of size `cell` in `length`; the window must hold a whole number of them.
int cells(double length, double cell, const char* field) {
  if (!(cell > 0.0)) throw std::invalid_argument(std::string(field) + " must be > 0");
  if (!divides_into_cells(length, cell))
    throw std::invalid_argument(std::string(field) + " = " + std::to_string(cell) +
                                " m must divide the window size " + std::to_string(length) + " m");
  return static_cast<int>(std::lround(length / cell));
}

// A cell index from a position in cells, clamped to [-1, n] before the conversion: a sphere far
// larger than the window gives positions beyond the int range (found by the CSV fuzzer).
int cell_index(double cells_from_origin, int n) {
  return static_cast<int>(std::clamp(cells_from_origin, -1.0, static_cast<double>(n)));
}

Field2D make_field(const LayerWindow& w, int nx, int ny, double fill) {
  Field2D f;
  f.x0 = w.x0;
  f.y0 = w.y0;
  f.nx = nx;
  f.ny = ny;
  f.dx = (w.x1 - w.x0) / nx;
  f.dy = (w.y1 - w.y0) / ny;
  f.value.assign(static_cast<std::size_t>(nx) * ny, fill);
  return f;
}

}  // namespace

bool divides_into_cells(double length, double cell) {
  if (!(cell > 0.0) || !(length > 0.0)) return false;
  const double n = length / cell;
  if (!(n < 1e9)) return false;  // and not NaN
  const long rounded = std::lround(n);
  return rounded >= 1 && std::abs(n - rounded) <= 1e-6 * std::max(1.0, n);
}

double Field2D::mean() const {
  double s = 0;
  for (double v : value) s += v;
  return value.empty() ? 0.0 : s / value.size();
}

double Field2D::stddev() const {
  if (value.empty()) return 0.0;
  const double m = mean();
  double s = 0;
  for (double v : value) s += (v - m) * (v - m);
  return std::sqrt(s / value.size());
}

LayerMetrics measure_layer(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                           const LayerMetricsOptions& o) {
  if (centres.size() != radii.size()) throw std::invalid_argument("measure_layer: centres and radii differ in length");
  const LayerWindow& w = o.window;
  if (!(w.x1 > w.x0 && w.y1 > w.y0)) throw std::invalid_argument("window: need x1 > x0 and y1 > y0");
  if (!(o.nominal_thickness > 0)) throw std::invalid_argument("nominal_thickness must be > 0");
  const double lx = w.x1 - w.x0, ly = w.y1 - w.y0;
  const int rx = cells(lx, o.ray_spacing, "ray_spacing"), ry = cells(ly, o.ray_spacing, "ray_spacing");
  const int px = cells(lx, o.profile_cell, "profile_cell"), py = cells(ly, o.profile_cell, "profile_cell");
  // Each profile cell takes the rays whose centres lie in it: a cell smaller than the ray
  // spacing could hold none.
  if (o.profile_cell < o.ray_spacing * (1 - 1e-9))
    throw std::invalid_argument("profile_cell must be >= ray_spacing");
  const int bx = cells(lx, o.bin_size, "bin_size"), by = cells(ly, o.bin_size, "bin_size");
  if (w.periodic_y > 0 && ly > w.periodic_y + 1e-12) throw std::invalid_argument("window wider than the y period");

  // Spheres that can reach the window, periodic images included.
  std::vector<Vec3> c;
  std::vector<double> r;
  LayerMetrics out;
  for (std::size_t i = 0; i < centres.size(); ++i) {
    const Vec3& x = centres[i];
    if (x.x() >= w.x0 && x.x() < w.x1 && x.y() >= w.y0 && x.y() < w.y1 && x.z() >= o.floor_z) ++out.particles_in_window;
    for (int image = -1; image <= 1; ++image) {
      if (image != 0 && !(w.periodic_y > 0)) continue;
      const Vec3 xi = x + Vec3(0, image * w.periodic_y, 0);
      if (xi.x() + radii[i] <= w.x0 || xi.x() - radii[i] >= w.x1 || xi.y() + radii[i] <= w.y0 ||
          xi.y() - radii[i] >= w.y1)
        continue;
      c.push_back(xi);
      r.push_back(radii[i]);
    }
  }

  // Surface profile: highest sphere intersection of each vertical ray, or the floor.
  std::vector<double> ray(static_cast<std::size_t>(rx) * ry, o.floor_z);
  const double ds = lx / rx;
  for (std::size_t s = 0; s < c.size(); ++s) {
    const int i0 = std::max(0, cell_index(std::ceil((c[s].x() - r[s] - w.x0) / ds - 0.5), rx));
    const int i1 = std::min(rx - 1, cell_index(std::floor((c[s].x() + r[s] - w.x0) / ds - 0.5), rx));
    const int j0 = std::max(0, cell_index(std::ceil((c[s].y() - r[s] - w.y0) / ds - 0.5), ry));
    const int j1 = std::min(ry - 1, cell_index(std::floor((c[s].y() + r[s] - w.y0) / ds - 0.5), ry));
    for (int j = j0; j <= j1; ++j) {
      const double dy = w.y0 + (j + 0.5) * ds - c[s].y();
      for (int i = i0; i <= i1; ++i) {
        const double dx = w.x0 + (i + 0.5) * ds - c[s].x();
        const double h2 = r[s] * r[s] - dx * dx - dy * dy;
        if (h2 < 0) continue;
        double& top = ray[i + static_cast<std::size_t>(rx) * j];
        top = std::max(top, c[s].z() + std::sqrt(h2));
      }
    }
  }
  out.surface_profile = make_field(w, px, py, 0.0);
  // Ray i's centre (i + 1/2) ds lies in cell floor((i + 1/2) px / rx): whole rays per cell or not
  // (a ray spacing of 20 um in cells of 50 um), every ray belongs to exactly one cell.
  for (int j = 0; j < ry; ++j)
    for (int i = 0; i < rx; ++i) {
      const int ci = std::min(px - 1, static_cast<int>((i + 0.5) * px / rx));
      const int cj = std::min(py - 1, static_cast<int>((j + 0.5) * py / ry));
      double& cell = out.surface_profile.value[ci + static_cast<std::size_t>(px) * cj];
      cell = std::max(cell, ray[i + static_cast<std::size_t>(rx) * j] - o.floor_z);
    }
  std::size_t bare = 0;  // a ray no sphere raised above the floor
  for (double top : ray) bare += top <= o.floor_z;
  out.bare_substrate_fraction = double(bare) / ray.size();
  out.layer_height = out.surface_profile.mean();
  out.layer_height_std = out.surface_profile.stddev();
  out.nominal_thickness = o.nominal_thickness;
  out.ray_spacing = o.ray_spacing;
  out.profile_cell = o.profile_cell;
  out.bin_size = o.bin_size;

  // Packing fraction per bin column over [floor, floor + t] and [floor, floor + t0].
  const double t = out.layer_height, t0 = o.nominal_thickness, bin = lx / bx, bin_y = ly / by;
  out.packing_fraction = make_field(w, bx, by, 0.0);
  out.packing_fraction_nominal = make_field(w, bx, by, 0.0);
  for (std::size_t s = 0; s < c.size(); ++s) {
    const int i0 = std::max(0, cell_index(std::floor((c[s].x() - r[s] - w.x0) / bin), bx));
    const int i1 = std::min(bx - 1, cell_index(std::floor((c[s].x() + r[s] - w.x0) / bin), bx));
    const int j0 = std::max(0, cell_index(std::floor((c[s].y() - r[s] - w.y0) / bin_y), by));
    const int j1 = std::min(by - 1, cell_index(std::floor((c[s].y() + r[s] - w.y0) / bin_y), by));
    for (int j = j0; j <= j1; ++j)
      for (int i = i0; i <= i1; ++i) {
        const Vec3 lo(w.x0 + i * bin, w.y0 + j * bin_y, o.floor_z);
        const std::size_t k = i + static_cast<std::size_t>(bx) * j;
        if (t > 0) out.packing_fraction.value[k] += sphere_box_volume(c[s], r[s], lo, lo + Vec3(bin, bin_y, t));
        out.packing_fraction_nominal.value[k] += sphere_box_volume(c[s], r[s], lo, lo + Vec3(bin, bin_y, t0));
      }
  }
  std::size_t empty = 0;
  for (std::size_t k = 0; k < out.packing_fraction.value.size(); ++k) {
    double& phi = out.packing_fraction.value[k];
    phi = t > 0 ? phi / (t * bin * bin_y) : 0.0;
    out.packing_fraction_nominal.value[k] /= t0 * bin * bin_y;
    if (phi < o.empty_bin_threshold) ++empty;
  }
  out.empty_bin_fraction = double(empty) / out.packing_fraction.value.size();

  // Sub-layers [k d, (k+1) d] over the whole window, up to t0.
  const double d = o.sublayer_thickness;
  if (d > 0)
    for (double z = 0; z < t0 - 1e-12; z += d) {
      Sublayer layer{z, std::min(z + d, t0), 0.0};
      const Vec3 lo(w.x0, w.y0, o.floor_z + layer.z_min), hi(w.x1, w.y1, o.floor_z + layer.z_max);
      double v = 0;
      for (std::size_t s = 0; s < c.size(); ++s) v += sphere_box_volume(c[s], r[s], lo, hi);
      layer.packing_fraction = v / (lx * ly * (layer.z_max - layer.z_min));
      out.sublayers.push_back(layer);
    }
  return out;
}

}  // namespace recoat
