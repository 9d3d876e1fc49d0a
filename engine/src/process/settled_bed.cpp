// The settled bed's cache key.
#include <sstream>
#include <string>

#include "recoat/recoating.hpp"

namespace recoat {
namespace {

void put(std::ostringstream& o, const char* name, double v) { o << name << '=' << v << '\n'; }

void put_law(std::ostringstream& o, const char* prefix, const ContactLaw& c) {
  const std::string p = prefix;
  put(o, (p + ".normal.stiffness").c_str(), c.normal.stiffness);
  put(o, (p + ".normal.restitution").c_str(), c.normal.restitution);
  put(o, (p + ".normal.tension_cutoff").c_str(), c.normal.tension_cutoff);
  put(o, (p + ".tangential.friction").c_str(), c.tangential.friction);
  put(o, (p + ".tangential.stiffness_ratio").c_str(), c.tangential.stiffness_ratio);
  put(o, (p + ".tangential.slip_history").c_str(), static_cast<int>(c.tangential.slip_history));
  put(o, (p + ".rolling.law").c_str(), static_cast<int>(c.rolling.law));
  put(o, (p + ".rolling.viscous_coefficient").c_str(), c.rolling.viscous_coefficient);
  put(o, (p + ".rolling.friction").c_str(), c.rolling.friction);
  put(o, (p + ".rolling.stiffness_ratio").c_str(), c.rolling.stiffness_ratio);
  put(o, (p + ".adhesion.surface_energy").c_str(), c.adhesion.surface_energy);
  put(o, (p + ".adhesion.hamaker").c_str(), c.adhesion.hamaker);
  put(o, (p + ".adhesion.cutoff_force_fraction").c_str(), c.adhesion.cutoff_force_fraction);
}
}  // namespace

std::string settling_key(const RecoatingSpec& s) {
  std::ostringstream o;
  o.precision(17);
  o << "recoat settled bed v3\n";  // v3: the reservoir's walls raised above its scene
  put(o, "particles", double(s.particles));
  o << "seed=" << s.seed << '\n';
  put(o, "psd.median_diameter", s.size_distribution.median_diameter);
  put(o, "psd.sigma", s.size_distribution.sigma);
  put(o, "psd.min_diameter", s.size_distribution.min_diameter);
  put(o, "psd.max_diameter", s.size_distribution.max_diameter);
  put(o, "psd.clamp", s.size_distribution.clamp);
  put(o, "material.density", s.material.density);
  put_law(o, "particle_particle", s.particle_particle);
  put_law(o, "particle_substrate", s.particle_substrate.value_or(s.particle_particle));
  put(o, "bed_width", s.bed_width);
  put(o, "reservoir_length", s.reservoir_length);
  put(o, "wall_thickness", s.wall_thickness);
  put(o, "settle_speed", s.settle_speed);
  put(o, "max_settle_time", s.max_settle_time);
  const SimulationOptions& n = s.options;
  put(o, "time_step", n.time_step);
  put(o, "time_step_factor", n.time_step_factor);
  put(o, "allow_unsafe_time_step", n.allow_unsafe_time_step);
  put(o, "threads", n.threads);  // sums are in thread order: the count changes the round-off
  put(o, "neighbor_search", static_cast<int>(n.neighbor_search));
  put(o, "force_path", static_cast<int>(n.force_path));
  put(o, "skin", n.skin);
  put(o, "sort_particles", n.sort_particles);
  put(o, "max_relative_overlap", n.max_relative_overlap);
  put(o, "kinetic_energy_factor", n.kinetic_energy_factor);
  put(o, "energy_check_interval", double(n.energy_check_interval));
  put(o, "sleep.enabled", n.sleep.enabled);
  put(o, "sleep.speed", n.sleep.speed);
  put(o, "sleep.acceleration", n.sleep.acceleration);
  put(o, "sleep.window", n.sleep.window);
  put(o, "sleep.check_interval", double(n.sleep.check_interval));
  put(o, "sleep.wake_distance", n.sleep.wake_distance);
  return o.str();
}

}  // namespace recoat
