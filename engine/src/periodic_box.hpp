#pragma once
// The domain box with its periodic directions: minimum-image shifts and wrapping.
#include <cmath>
#include <cstdint>
#include <vector>

#include "recoat/scene.hpp"

namespace recoat::detail {

struct PeriodicBox {
  Vec3 lo = Vec3::Zero(), hi = Vec3::Zero(), length = Vec3::Zero();
  bool periodic[3] = {false, false, false};
  // shift[code] for code = (sx+1) + 3(sy+1) + 9(sz+1), s in {-1,0,1}: the vector added to
  // x_j - x_i to reach the image of j nearest to i. Code 13 is no shift.
  Vec3 shift[27];
  static constexpr std::uint8_t kNoShift = 13;
  std::vector<Box> sinks;  // Domain::sinks

  PeriodicBox() = default;
  explicit PeriodicBox(const Domain& d) : lo(d.lo), hi(d.hi), length(d.hi - d.lo), sinks(d.sinks) {
    for (int a = 0; a < 3; ++a) periodic[a] = d.periodic[a];
    for (int c = 0; c < 27; ++c) {
      const int s[3] = {c % 3 - 1, (c / 3) % 3 - 1, c / 9 - 1};
      for (int a = 0; a < 3; ++a) shift[c][a] = s[a] * length[a];
    }
  }

  // Image code of the nearest image of a point at separation d (= x_j - x_i).
  std::uint8_t image_code(const Vec3& d) const {
    int code = 0, mul = 1;
    for (int a = 0; a < 3; ++a, mul *= 3) {
      int s = 0;
      if (periodic[a]) {
        if (d[a] > 0.5 * length[a]) s = -1;
        else if (d[a] < -0.5 * length[a]) s = 1;
      }
      code += (s + 1) * mul;
    }
    return static_cast<std::uint8_t>(code);
  }

  void wrap(Vec3& x) const {
    for (int a = 0; a < 3; ++a) {
      if (!periodic[a]) continue;
      if (x[a] < lo[a] || x[a] >= hi[a]) {
        x[a] -= std::floor((x[a] - lo[a]) / length[a]) * length[a];
        if (x[a] >= hi[a]) x[a] = lo[a];  // round-off at the upper edge
      }
    }
  }

  // Outside the domain or inside a sink: the particle is removed.
  bool outside(const Vec3& x) const {
    for (int a = 0; a < 3; ++a)
      if (!periodic[a] && (x[a] < lo[a] || x[a] > hi[a])) return true;
    for (const Box& s : sinks) {
      bool in = true;
      for (int a = 0; a < 3; ++a) in = in && (periodic[a] || (x[a] >= s.lo[a] && x[a] <= s.hi[a]));
      if (in) return true;
    }
    return false;
  }
};

}  // namespace recoat::detail
