// The recoating spec's defaults of the paper and its validation.
#include <cmath>
#include <sstream>

#include "recoat/recoating.hpp"

namespace recoat {

double paper_stiffness(double gamma) { return 0.05 * std::max(1.0, gamma / 1e-4); }

ContactLaw paper_reference_law() {
  ContactLaw law;
  law.normal = {0.05, 0.4, true};
  law.tangential.friction = 0.4;
  law.adhesion = {1e-4, 40e-20, 0.01};
  return law;
}

std::vector<FieldError> validate(const RecoatingSpec& s) {
  std::vector<FieldError> e;
  auto text = [](double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  };
  auto positive = [&](const char* f, double v) {
    if (!(v > 0 && std::isfinite(v))) e.push_back({f, text(v), "> 0 and finite"});
  };
  positive("bed_length", s.bed_length);
  positive("bed_width", s.bed_width);
  positive("nominal_thickness", s.nominal_thickness);
  positive("reservoir_length", s.reservoir_length);
  positive("wall_thickness", s.wall_thickness);
  positive("blade_thickness", s.blade_thickness);
  positive("blade_height", s.blade_height);
  positive("overflow_length", s.overflow_length);
  positive("piston_speed", s.piston_speed);
  positive("blade_speed", s.blade_speed);
  positive("settle_speed", s.settle_speed);
  positive("max_settle_time", s.max_settle_time);
  if (!(s.blade_gap >= 0 && std::isfinite(s.blade_gap))) e.push_back({"blade_gap", text(s.blade_gap), ">= 0 and finite"});
  if (!(s.dose >= 0 && std::isfinite(s.dose))) e.push_back({"dose", text(s.dose), ">= 0 (0: automatic)"});
  if (!(s.blade_travel_past_bed >= 0)) e.push_back({"blade_travel_past_bed", text(s.blade_travel_past_bed), ">= 0"});
  if (s.particles < 1) e.push_back({"particles", "0", ">= 1"});
  if (!(s.material.density > 0)) e.push_back({"material.density", text(s.material.density), "> 0"});
  if (!(s.size_distribution.median_diameter > 0 && s.size_distribution.min_diameter > 0 &&
        s.size_distribution.max_diameter >= s.size_distribution.min_diameter && s.size_distribution.sigma >= 0))
    e.push_back({"size_distribution", "median " + text(s.size_distribution.median_diameter) + ", [" +
                                          text(s.size_distribution.min_diameter) + ", " +
                                          text(s.size_distribution.max_diameter) + "]",
                 "median > 0, sigma >= 0, 0 < min_diameter <= max_diameter"});
  if (e.empty() && s.nominal_thickness + s.blade_gap < s.size_distribution.min_diameter)
    e.push_back({"nominal_thickness", text(s.nominal_thickness),
                 ">= min_diameter - blade_gap: otherwise no particle fits under the blade"});
  return e;
}

}  // namespace recoat
