#pragma once
// Structure-of-arrays particle state. One array per property, indexed by storage index
// (a plain std::uint32_t, reordered along the cell grid on rebuild); the stable id of
// storage slot i is id[i]. Access idiom in hot loops: take the raw data() pointers once.
#include <cstdint>
#include <vector>

#include "recoat/vec.hpp"

namespace recoat::detail {

using Index = std::uint32_t;

struct ParticleStore {
  std::vector<Vec3> x;      // position [m]
  std::vector<Vec3> v;      // velocity [m/s] (half-step value while forces are evaluated)
  std::vector<Vec3> w;      // angular velocity [rad/s]
  std::vector<Vec3> f;      // interaction force [N] (gravity is added in the kick)
  std::vector<Vec3> t;      // interaction moment [N m]
  std::vector<Vec3> x_build;  // position when the neighbour lists were last built
  std::vector<double> radius, inv_radius, mass, inv_mass, inv_inertia;
  std::vector<int> material;
  std::vector<std::uint64_t> id;
  std::vector<std::uint8_t> fixed;  // 1: velocity prescribed, not integrated
  std::vector<std::uint8_t> asleep;  // 1: at rest, not integrated (SleepOptions)
  std::vector<std::uint16_t> calm;   // consecutive sleep checks this particle was calm

  std::size_t size() const { return x.size(); }

  // Reorders (and drops) slots: slot k of the result is old slot order[k].
  void permute(const std::vector<Index>& order, int threads = 1) {
    const std::size_t m = order.size();
    auto apply = [&](auto& a) {
      std::remove_reference_t<decltype(a)> b(m);
#pragma omp parallel for num_threads(threads) schedule(static)
      for (std::size_t k = 0; k < m; ++k) b[k] = a[order[k]];
      a.swap(b);
    };
    apply(x); apply(v); apply(w); apply(f); apply(t); apply(x_build);
    apply(radius); apply(inv_radius); apply(mass); apply(inv_mass); apply(inv_inertia);
    apply(material); apply(id); apply(fixed); apply(asleep); apply(calm);
  }
};

}  // namespace recoat::detail
