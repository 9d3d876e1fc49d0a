// The recoating spec's defaults of the paper and its validation.
#include <cmath>
#include <sstream>

#include "recoat/layer_metrics.hpp"

#include "recoat/recoating.hpp"

namespace recoat {

double paper_stiffness(double gamma) { return 0.05 * std::max(1.0, gamma / 1e-4); }

ContactLaw paper_reference_law() {
  ContactLaw law;
  law.normal = {0.05, 0.4, true};
  law.tangential.friction = 0.4;
  law.adhesion = {1e-4, 40e-20, 0.01};
  // The paper's rolling law is unknown (docs/model.md Q1); this one brings the study's layers
  // nearest the paper's numbers at both ends of its range (studies/meier2019/results/rolling.md).
  law.rolling.law = RollingLaw::spring;
  law.rolling.friction = 0.1;
  return law;
}

// Fields are named by their paths in the JSON spec (schemas/recoating-spec.schema.json), the
// names a user wrote.
// The layer metrics' resolution, checked before the run rather than by measure_layer at its end:
// the window (default 0.2-0.8 of the bed, the bed's width) must hold whole rays, profile cells
// and bins, and a profile cell at least one ray.
static void validate_metrics(const RecoatingSpec& s, std::vector<FieldError>& e) {
  auto text = [](double v) {
    std::ostringstream o;
    o << v;
    return o.str();
  };
  const bool own_window = s.window_x1 > s.window_x0;
  const double x0 = own_window ? s.window_x0 : 0.2 * s.bed_length, x1 = own_window ? s.window_x1 : 0.8 * s.bed_length;
  if (own_window && x1 > s.bed_length * (1 + 1e-12)) {
    e.push_back({"metrics.window.x1", text(x1), "<= bed.length (" + text(s.bed_length) + " m)"});
    return;
  }
  const double lx = x1 - x0, ly = s.bed_width;
  const std::string window = text(lx) + " m x " + text(ly) + " m";
  const LayerMetricsOptions& m = s.metrics;
  for (const auto& [field, cell] : {std::pair<const char*, double>{"metrics.ray_spacing", m.ray_spacing},
                                    {"metrics.profile_cell", m.profile_cell},
                                    {"metrics.bin_size", m.bin_size}})
    if (!(cell > 0) || !divides_into_cells(lx, cell) || !divides_into_cells(ly, cell))
      e.push_back({field, text(cell), "> 0 and dividing the metrics window (" + window + ") into whole cells"});
  if (e.empty() && m.profile_cell < m.ray_spacing * (1 - 1e-9))
    e.push_back({"metrics.profile_cell", text(m.profile_cell),
                 ">= metrics.ray_spacing (" + text(m.ray_spacing) + " m): each profile cell holds at least one ray"});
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
  positive("process.dose_layers", s.dose_layers);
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
  if (e.empty()) validate_metrics(s, e);
  return e;
}

}  // namespace recoat
