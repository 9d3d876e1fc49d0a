// libFuzzer target: `recoat analyze`'s particle CSV reader, and the layer metrics of what it
// reads in a fixed window. Bad rows may be refused; nothing may crash, and what is read and
// measured must hold the reader's and the metrics' promises (a broken one aborts).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <string>

#include "fuzz_assert.hpp"
#include "recoat/errors.hpp"
#include "recoat/layer_metrics.hpp"
#include "recoat/particles_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  std::vector<recoat::Vec3> centres;
  std::vector<double> radii;
  try {
    recoat::read_particles_csv(in, "fuzz.csv", centres, radii);
  } catch (const recoat::InvalidScene& e) {
    FUZZ_ASSERT(e.errors().size() == 1 && e.errors()[0].field.rfind("fuzz.csv", 0) == 0);
    return 0;
  }
  // Every particle read is finite with a positive radius.
  FUZZ_ASSERT(centres.size() == radii.size());
  for (std::size_t i = 0; i < radii.size(); ++i) FUZZ_ASSERT(centres[i].allFinite() && radii[i] > 0 && std::isfinite(radii[i]));
  recoat::LayerMetricsOptions o;
  o.nominal_thickness = 100e-6;
  o.window.x0 = 0;
  o.window.x1 = 0.5e-3;
  o.window.y0 = 0;
  o.window.y1 = 0.2e-3;
  try {
    const recoat::LayerMetrics m = recoat::measure_layer(centres, radii, o);
    // Packing fractions are fractions of a bin's volume; nothing in the window is never negative.
    FUZZ_ASSERT(m.particles_in_window <= centres.size());
    // ... and no more than one full bin per sphere (a sphere fills at most its bin), to the
    // rounding of a bin's corners taken relative to a centre: eps (|x| + r) per corner coordinate.
    double reach = 0;
    for (std::size_t i = 0; i < radii.size(); ++i) reach = std::max(reach, centres[i].cwiseAbs().maxCoeff() + radii[i]);
    const double rounding = 4 * std::numeric_limits<double>::epsilon() * reach *
                            (2 / o.bin_size + (m.layer_height > 0 ? 1 / m.layer_height : 0.0));
    const double spheres = double(centres.size());
    for (double phi : m.packing_fraction.value)
      FUZZ_ASSERT(std::isfinite(phi) && phi >= -1e-12 && phi <= spheres * (1 + 1e-9 + rounding) + 1e-12);
    FUZZ_ASSERT(m.empty_bin_fraction >= 0 && m.empty_bin_fraction <= 1);
    FUZZ_ASSERT(m.bare_substrate_fraction >= 0 && m.bare_substrate_fraction <= 1);
  } catch (const std::invalid_argument&) {  // measure_layer's refusal of impossible options
  }
  return 0;
}
