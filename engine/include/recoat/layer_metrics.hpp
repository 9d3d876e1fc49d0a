#pragma once
// Powder-layer quality metrics of Meier et al. (seed paper section 3.1, docs/model.md section 12),
// for any set of spheres: the surface profile z_int(x, y), the packing fraction fields
// Phi_t(x, y) and Phi_t0(x, y), their means and standard deviations, sub-layer packing and blank
// spots. The bed floor is z = floor_z; all lengths in metres.
#include <cstdint>
#include <vector>

#include "recoat/vec.hpp"

namespace recoat {

struct LayerWindow {
  double x0 = 1e-3, x1 = 4e-3;  // evaluation window [m]: the central 3 x 1 mm of the 5 x 1 mm bed
  double y0 = 0.0, y1 = 1e-3;
  // Period along y [m] of a bed periodic in y (0: not periodic). Spheres crossing the periodic
  // boundary then count with their image.
  double periodic_y = 0.0;
};

struct LayerMetricsOptions {
  LayerWindow window;
  double floor_z = 0.0;
  double nominal_thickness = 150e-6;  // t0 [m]
  // Vertical rays on a grid of this spacing (Delta_SR). The paper gives no value: d_min/8 =
  // 2.5 um, the paper's voxel size, puts a ray within 1.8 um of every apex, so the highest ray
  // on the smallest (10 um) sphere is within 0.2 um of its top.
  double ray_spacing = 2.5e-6;
  // z_int is the highest ray in each cell of this size (Delta_SR,int). The paper gives no value;
  // 20 um is calibrated on the study's paper-scale runs at the defaults against its statements
  // for gamma = 0 and 4 gamma_0 (studies/meier2019/calibration.md: t/t0 0.93, std z_int 0.21
  // d_max,0, <Phi_t> 0.56 at gamma = 0, the paper's ~0.90, ~0.20 and almost 0.60; t/t0 0.70 and
  // std z_int 0.75 at 4 gamma_0, the paper's ~0.70 and above 0.6).
  double profile_cell = 20e-6;
  double bin_size = 100e-6;          // Delta_PF [m]
  double sublayer_thickness = 50e-6; // d_max,0 [m]: sub-layers [0, d], [d, 2d], ...
  double empty_bin_threshold = 0.01; // a bin with Phi_t below this is a blank spot
};

struct Field2D {
  double x0 = 0, y0 = 0, dx = 0, dy = 0;  // origin of cell (0, 0) and cell size [m]
  int nx = 0, ny = 0;
  std::vector<double> value;  // nx * ny, x fastest: value[ix + nx * iy]
  double mean() const;
  double stddev() const;  // population standard deviation
};

struct Sublayer {
  double z_min = 0, z_max = 0;  // above the floor [m]
  double packing_fraction = 0;
};

struct LayerMetrics {
  Field2D surface_profile;             // z_int [m] above the floor
  Field2D packing_fraction;            // Phi_t
  Field2D packing_fraction_nominal;    // Phi_t0
  double layer_height = 0;             // t = mean z_int [m]
  double layer_height_std = 0;         // std z_int [m]
  double nominal_thickness = 0;        // t0 [m]
  std::vector<Sublayer> sublayers;     // up to t0
  double empty_bin_fraction = 0;
  // The substrate seen from above: the fraction of the surface-profile rays that meet no sphere.
  // A continuous layer hides nearly all of it (gamma = 0 at t0 = 3 d_max,0: 1e-4), a sparse one
  // does not (t0 = d_max,0: about half); a dense single layer of equal spheres leaves at least
  // 1 - pi / (2 sqrt 3) = 9 %. The paper's "blank spots", at the ray spacing's resolution.
  double bare_substrate_fraction = 0;
  std::size_t particles_in_window = 0; // centres inside the window and below the floor + 2 t0
  // The resolutions these were measured at (Delta_SR, Delta_SR,int, Delta_PF [m]): the numbers
  // above depend on them, so a result says which it is.
  double ray_spacing = 0, profile_cell = 0, bin_size = 0;
};

// Whether `length` holds a whole number of cells of size `cell` (to 1e-6 of a cell): the window
// must, for the ray spacing, the profile cell and the bin size alike.
bool divides_into_cells(double length, double cell);

// The metrics for spheres at `centres` with `radii`. Throws std::invalid_argument for a window
// that does not hold whole cells, or a profile cell smaller than the ray spacing.
LayerMetrics measure_layer(const std::vector<Vec3>& centres, const std::vector<double>& radii,
                           const LayerMetricsOptions& options);

// Exact volume of a sphere inside an axis-aligned box (area of disc-rectangle slices in closed
// form, integrated over z by Gauss-Legendre between the slices' breakpoints).
double sphere_box_volume(const Vec3& centre, double radius, const Vec3& lo, const Vec3& hi);
// The paper's voxel integration: voxels of edge `voxel` whose centres lie in sphere and box.
double sphere_box_volume_voxels(const Vec3& centre, double radius, const Vec3& lo, const Vec3& hi, double voxel);

}  // namespace recoat
