#pragma once
// The recoating process's geometry, computed once from a spec: every scene of the process (the
// reservoir's first settle, the whole process) and every bound on it (plan_recoating) takes its
// walls, domain, blade travel and dose from here.
#include <cstddef>
#include <string>
#include <vector>

#include "recoat/recoating.hpp"

namespace recoat::process {

// Wall indices in the whole scene (recoating_scene()).
enum WallIndex : std::size_t { kPiston, kReservoirWall, kSeparator, kBedFloor, kBedRightWall, kBlade };

struct Layout {
  double w, xr0, xr1;   // wall thickness; reservoir x range [xr0, xr1] (xr1 = -w)
  double piston_top;    // initial piston top z
  double grid_top;      // top of the initial particle grid
  double x_min, x_max, z_min, z_max;  // the whole scene's domain (y: [0, bed_width], periodic)

  // For a valid spec whose particles have this total volume [m^3].
  static Layout of(const RecoatingSpec& s, double particle_volume);
};

double sphere_volume_sum(const std::vector<double>& radii);

// The whole scene's walls at their starting places, in WallIndex order.
std::vector<Wall> process_walls(const RecoatingSpec& s, const Layout& l);
Domain process_domain(const RecoatingSpec& s, const Layout& l);

// The first settle's scene: the whole scene's piston and the reservoir's two side walls, at the
// same places, raised above its domain so that no particle rests on a wall top or leaves the
// reservoir. Its settled particles therefore touch only faces the whole scene has at the same
// places (the parked blade's face is the reservoir wall's, continued upwards), so they are a
// valid start of the whole scene; and nothing in it depends on the bed, blade, dose or layer.
std::vector<Wall> reservoir_walls(const RecoatingSpec& s, const Layout& l);
Domain reservoir_domain(const RecoatingSpec& s, const Layout& l);

// Particles lost (out of the domain, not into the overflow) are powder the layer did not get. A
// few per run are the known squeeze at the reservoir wall (ARCHITECTURE.md, "Where losses come
// from"); from 0.1 % of the powder on, the scene does not hold its powder, and the warning says
// through which face it left. "" below that.
std::string lost_warning(const RecoatingSpec& s, const Layout& l, const std::vector<RemovedParticle>& lost);

// The blade's path: from its parked place left of the reservoir to past the right bed wall.
double blade_travel(const RecoatingSpec& s, const Layout& l);
// The piston's rise: the spec's dose, or (automatic) up to the bed edges from a powder top at
// `powder_top`, then by 1.5 layers' volume.
double dose(const RecoatingSpec& s, double powder_top);

}  // namespace recoat::process
