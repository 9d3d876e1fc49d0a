// libFuzzer target: `recoat analyze`'s particle CSV reader, and the layer metrics of what it
// reads in a fixed window. Bad rows may be refused (InvalidScene); nothing may crash.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "recoat/errors.hpp"
#include "recoat/layer_metrics.hpp"
#include "recoat/particles_csv.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  std::vector<recoat::Vec3> centres;
  std::vector<double> radii;
  try {
    recoat::read_particles_csv(in, "fuzz.csv", centres, radii);
    recoat::LayerMetricsOptions o;
    o.nominal_thickness = 100e-6;
    o.window.x0 = 0;
    o.window.x1 = 0.5e-3;
    o.window.y0 = 0;
    o.window.y1 = 0.2e-3;
    recoat::measure_layer(centres, radii, o);
  } catch (const recoat::InvalidScene&) {
  } catch (const std::invalid_argument&) {  // measure_layer's refusal of impossible options
  }
  return 0;
}
