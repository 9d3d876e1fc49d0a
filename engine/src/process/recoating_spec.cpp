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

// Fields are named by their paths in the JSON spec (schemas/recoating-spec.schema.json), the
// names a user wrote.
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
  auto non_negative = [&](const char* f, double v, const char* allowed) {
    if (!(v >= 0 && std::isfinite(v))) e.push_back({f, text(v), allowed});
  };
  positive("bed.length", s.bed_length);
  positive("bed.width", s.bed_width);
  positive("bed.nominal_thickness", s.nominal_thickness);
  positive("bed.reservoir_length", s.reservoir_length);
  positive("bed.wall_thickness", s.wall_thickness);
  positive("bed.overflow_length", s.overflow_length);
  positive("blade.thickness", s.blade_thickness);
  positive("blade.height", s.blade_height);
  positive("blade.speed", s.blade_speed);
  positive("process.piston_speed", s.piston_speed);
  positive("process.settle_speed", s.settle_speed);
  positive("process.max_settle_time", s.max_settle_time);
  non_negative("blade.gap", s.blade_gap, ">= 0 and finite");
  non_negative("process.dose", s.dose, ">= 0 (0: automatic)");
  non_negative("process.blade_travel_past_bed", s.blade_travel_past_bed, ">= 0 and finite");
  if (s.particles < 1) e.push_back({"powder.particles", "0", ">= 1"});
  positive("powder.density", s.material.density);
  const SizeDistribution& d = s.size_distribution;
  positive("powder.size_distribution.median_diameter", d.median_diameter);
  positive("powder.size_distribution.min_diameter", d.min_diameter);
  non_negative("powder.size_distribution.sigma", d.sigma, ">= 0 and finite");
  if (!(d.max_diameter >= d.min_diameter && std::isfinite(d.max_diameter)))
    e.push_back({"powder.size_distribution.max_diameter", text(d.max_diameter),
                 ">= min_diameter (" + text(d.min_diameter) + ") and finite"});
  if (e.empty() && s.nominal_thickness + s.blade_gap < d.min_diameter)
    e.push_back({"bed.nominal_thickness", text(s.nominal_thickness),
                 ">= powder.size_distribution.min_diameter - blade.gap (" + text(d.min_diameter - s.blade_gap) +
                     "): otherwise no particle fits under the blade"});
  return e;
}

}  // namespace recoat
