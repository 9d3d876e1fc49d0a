// libFuzzer target: `recoat analyze`'s particle CSV reader, and the layer metrics of what it
// reads in a fixed window. Bad rows may be refused; nothing may crash, and what is read and
// measured must hold the reader's and the metrics' promises (a broken one aborts).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "recoat/errors.hpp"
#include "recoat/layer_metrics.hpp"
#include "recoat/particles_csv.hpp"

namespace {

void require(bool ok) {
  if (!ok) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  std::vector<recoat::Vec3> centres;
  std::vector<double> radii;
  try {
    recoat::read_particles_csv(in, "fuzz.csv", centres, radii);
  } catch (const recoat::InvalidScene& e) {
    require(e.errors().size() == 1 && e.errors()[0].field.rfind("fuzz.csv", 0) == 0);
    return 0;
  }
  // Every particle read is finite with a positive radius.
  require(centres.size() == radii.size());
  for (std::size_t i = 0; i < radii.size(); ++i) require(centres[i].allFinite() && radii[i] > 0 && std::isfinite(radii[i]));
  recoat::LayerMetricsOptions o;
  o.nominal_thickness = 100e-6;
  o.window.x0 = 0;
  o.window.x1 = 0.5e-3;
  o.window.y0 = 0;
  o.window.y1 = 0.2e-3;
  try {
    const recoat::LayerMetrics m = recoat::measure_layer(centres, radii, o);
    // Packing fractions are fractions of a bin's volume; nothing in the window is never negative.
    require(m.particles_in_window <= centres.size());
    for (double phi : m.packing_fraction.value) require(std::isfinite(phi) && phi >= -1e-12);
    require(m.empty_bin_fraction >= 0 && m.empty_bin_fraction <= 1);
  } catch (const std::invalid_argument&) {  // measure_layer's refusal of impossible options
  }
  return 0;
}
