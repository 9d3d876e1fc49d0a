#include "process/layout.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace recoat::process {
namespace {

Box y_box(double x0, double x1, double z0, double z1, double width) {
  return Box{Vec3(x0, -width, z0), Vec3(x1, 2 * width, z1)};  // spans the periodic y range
}

// The piston and the reservoir's side walls, their tops at `side_top`.
std::vector<Wall> reservoir_part(const RecoatingSpec& s, const Layout& l, double side_top) {
  const double W = s.bed_width;
  return {
      {"reservoir_piston", y_box(l.xr0, l.xr1, l.piston_top - l.w, l.piston_top, W), Vec3::Zero(), 1},
      {"reservoir_wall", y_box(l.xr0 - s.blade_thickness, l.xr0, l.z_min - l.w, side_top, W), Vec3::Zero(), 1},
      {"bed_left_wall", y_box(l.xr1, 0.0, l.z_min - l.w, side_top, W), Vec3::Zero(), 1},
  };
}

double reservoir_top(const Layout& l) { return l.grid_top + 1e-4; }

}  // namespace

Layout Layout::of(const RecoatingSpec& s, double particle_volume) {
  Layout l;
  l.w = s.wall_thickness;
  l.xr1 = -l.w;
  l.xr0 = l.xr1 - s.reservoir_length;
  // Settled powder height at a packing of about 0.55; start the piston so that its top sits a
  // fifth of that below the bed edges: the blade sees no powder before the dose.
  const double settled = particle_volume / (0.55 * s.reservoir_length * s.bed_width);
  l.piston_top = -1.2 * settled - s.size_distribution.max_diameter;
  const double pitch = s.size_distribution.max_diameter * 1.05;
  const double per_layer = std::floor(s.reservoir_length / pitch) * std::floor(s.bed_width / pitch);
  l.grid_top = l.piston_top + pitch * (std::ceil(s.particles / std::max(1.0, per_layer)) + 1);
  l.x_min = l.xr0 - s.blade_thickness - l.w;
  l.x_max = s.bed_length + l.w + s.overflow_length;
  l.z_min = std::min(l.piston_top, -s.nominal_thickness) - 4 * l.w;
  // Headroom above the blade's top: the heap the blade pushes climbs its face, and at ten times
  // the paper's speed it rose past a 0.1 mm ceiling and 6 % of the powder left the domain (a
  // 42,000-particle run at 0.1 m/s). A particle thrown at the blade's speed rises V_B^2 / 2g; twice
  // that, at least 0.1 mm (the paper's speed keeps the 0.1 mm it always had).
  const double g = Scene{}.gravity.norm();
  l.z_max = std::max(l.grid_top, s.blade_gap + s.blade_height) + std::max(1e-4, s.blade_speed * s.blade_speed / g);
  return l;
}

double sphere_volume_sum(const std::vector<double>& radii) {
  double v = 0;
  for (double r : radii) v += 4.0 / 3.0 * std::numbers::pi * r * r * r;
  return v;
}

std::vector<Wall> process_walls(const RecoatingSpec& s, const Layout& l) {
  const double W = s.bed_width, t0 = s.nominal_thickness, L = s.bed_length;
  std::vector<Wall> walls = reservoir_part(s, l, 0.0);
  walls.push_back({"bed_floor", y_box(0.0, L, -t0 - l.w, -t0, W), Vec3::Zero(), 1});
  walls.push_back({"bed_right_wall", y_box(L, L + l.w, l.z_min - l.w, 0.0, W), Vec3::Zero(), 1});
  walls.push_back({"blade", y_box(l.xr0 - s.blade_thickness, l.xr0, s.blade_gap, s.blade_gap + s.blade_height, W),
                   Vec3::Zero(), 2});
  return walls;
}

Domain process_domain(const RecoatingSpec& s, const Layout& l) {
  Domain d;
  d.lo = Vec3(l.x_min, 0, l.z_min);
  d.hi = Vec3(l.x_max, s.bed_width, l.z_max);
  d.periodic[0] = false;
  d.periodic[1] = true;
  d.periodic[2] = false;
  // The overflow pit: past the right bed wall and a diameter and a half below its top, a
  // particle can touch neither the blade (above the bed's top) nor a particle at or above that
  // top, nor one in the bed (behind the wall, thicker than a diameter); it only falls on to the
  // domain floor, and a falling particle is the fastest mover of the scene, so it alone would
  // set how often the neighbour lists are rebuilt. It is removed on entry (counted as overflow).
  const double d_max = s.size_distribution.max_diameter;
  if (l.w > d_max)
    d.sinks.push_back(Box{Vec3(s.bed_length + l.w, 0, l.z_min - 1.0), Vec3(l.x_max + 1.0, s.bed_width, -1.5 * d_max)});
  return d;
}

std::vector<Wall> reservoir_walls(const RecoatingSpec& s, const Layout& l) {
  return reservoir_part(s, l, reservoir_top(l) + l.w);
}

Domain reservoir_domain(const RecoatingSpec& s, const Layout& l) {
  Domain d;
  d.lo = Vec3(l.xr0 - 2 * l.w, 0, l.piston_top - 4 * l.w);
  d.hi = Vec3(l.xr1 + 2 * l.w, s.bed_width, reservoir_top(l));
  d.periodic[0] = false;
  d.periodic[1] = true;
  d.periodic[2] = false;
  return d;
}

std::string lost_warning(const RecoatingSpec& s, const Layout& l, const std::vector<RemovedParticle>& lost) {
  // One or two particles thrown over the reservoir wall by the blade's trailing edge are the known
  // squeeze (ARCHITECTURE.md, "Where losses come from"); in a toy scene they alone are 0.1 %.
  constexpr std::size_t kFewestWorthAWarning = 3;
  if (lost.size() < kFewestWorthAWarning || static_cast<double>(lost.size()) < 1e-3 * static_cast<double>(s.particles)) return "";
  std::size_t top = 0, floor = 0, left = 0;
  for (const auto& r : lost) {
    if (r.position.z() >= l.z_max) ++top;
    else if (r.position.z() <= l.z_min) ++floor;
    else if (r.position.x() <= l.x_min) ++left;
  }
  std::ostringstream w;
  w << "lost: " << lost.size() << " particles (" << 100.0 * static_cast<double>(lost.size()) / static_cast<double>(s.particles)
    << " % of the powder) left the domain other than through the overflow: " << top << " through its top (z = "
    << 1e3 * l.z_max << " mm), " << floor << " through its floor, " << left << " through its left end, "
    << lost.size() - top - floor - left << " elsewhere; the layer got less powder than the dose";
  if (top > 0) w << ". Through the top: the powder rose above the blade; raise blade.height";
  return w.str();
}

double blade_travel(const RecoatingSpec& s, const Layout& l) {
  return (s.bed_length + l.w + s.blade_travel_past_bed) - (l.xr0 - s.blade_thickness);
}

double dose(const RecoatingSpec& s, double powder_top) {
  return s.dose > 0 ? s.dose : -powder_top + s.dose_layers * s.nominal_thickness * s.bed_length / s.reservoir_length;
}

}  // namespace recoat::process
