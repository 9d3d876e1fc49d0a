#include "neighbors/neighbor_search.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>

namespace recoat::detail {

void CellGrid::setup(const PeriodicBox& box, double min_cell, std::size_t max_cells) {
  box_ = box;
  double cell = min_cell;
  for (;;) {
    std::size_t total = 1;
    for (int a = 0; a < 3; ++a) {
      n_[a] = std::max(1, static_cast<int>(std::floor(box.length[a] / cell)));
      total *= static_cast<std::size_t>(n_[a]);
    }
    if (total <= max_cells) break;
    cell *= 1.26;  // coarser grid for huge, sparse domains: more candidates, bounded memory
  }
  for (int a = 0; a < 3; ++a) inv_cell_[a] = n_[a] / box.length[a];
}

int CellGrid::cell_of(const Vec3& x) const {
  int c[3];
  for (int a = 0; a < 3; ++a) {
    c[a] = static_cast<int>(std::floor((x[a] - box_.lo[a]) * inv_cell_[a]));
    c[a] = std::clamp(c[a], 0, n_[a] - 1);
  }
  return c[0] + n_[0] * (c[1] + n_[1] * c[2]);
}

void CellGrid::bin(const std::vector<Vec3>& x, const std::vector<Index>& subset) {
  const std::size_t cells = static_cast<std::size_t>(n_[0]) * n_[1] * n_[2];
  cell_.assign(x.size(), -1);
  cell_start_.assign(cells + 1, 0);
  for (Index i : subset) {
    cell_[i] = cell_of(x[i]);
    ++cell_start_[cell_[i] + 1];
  }
  for (std::size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  order_.resize(subset.size());
  std::vector<Index> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (Index i : subset) order_[fill[cell_[i]]++] = i;  // stable: keeps storage order in a cell
}

void CellGrid::build_pairs(const ParticleStore& p, const PeriodicBox& box, double extra, int threads,
                           PairList& out) const {
  const std::size_t n = p.size();
  bool sorted = order_.size() == n;
  for (std::size_t k = 0; sorted && k < n; ++k) sorted = order_[k] == k;
  std::vector<std::vector<Index>> js(threads);
  std::vector<std::vector<std::uint8_t>> imgs(threads);
  std::vector<Index> count(n + 1, 0);

#pragma omp parallel num_threads(threads)
  {
    const int nt = omp_get_num_threads(), tid = omp_get_thread_num();
    const std::size_t i0 = n * tid / nt, i1 = n * (tid + 1) / nt;
    auto& jl = js[tid];
    auto& il = imgs[tid];
    int neigh[27];
    std::uint8_t neigh_image[27];  // image code of the cell as reached from i's cell
    // With >= 3 cells along every periodic axis, the stencil cell fixes the nearest image;
    // otherwise one cell stands for several images and each pair finds its own.
    bool per_cell_image = true;
    for (int a = 0; a < 3; ++a) per_cell_image = per_cell_image && (!box.periodic[a] || n_[a] >= 3);
    for (std::size_t i = i0; i < i1; ++i) {
      const int ci = cell_[i];
      if (ci < 0) continue;
      const int c[3] = {ci % n_[0], (ci / n_[0]) % n_[1], ci / (n_[0] * n_[1])};
      int m = 0;
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int d[3] = {dx, dy, dz};
            int q[3], code = 0;
            bool ok = true;
            for (int a = 0, mul = 1; a < 3 && ok; ++a, mul *= 3) {
              q[a] = c[a] + d[a];
              int s = 0;  // a cell past the upper face is the lower cell shifted by +L
              if (q[a] < 0 || q[a] >= n_[a]) {
                if (box.periodic[a]) {
                  s = q[a] < 0 ? -1 : 1;
                  q[a] = (q[a] + n_[a]) % n_[a];
                } else {
                  ok = false;
                }
              }
              code += (s + 1) * mul;
            }
            if (ok) {
              neigh_image[m] = static_cast<std::uint8_t>(code);
              neigh[m++] = q[0] + n_[0] * (q[1] + n_[1] * q[2]);
            }
          }
      if (!per_cell_image) {  // periodic axes with < 3 cells repeat cells
        std::sort(neigh, neigh + m);
        m = static_cast<int>(std::unique(neigh, neigh + m) - neigh);
      }
      const Vec3 xi = p.x[i];
      const double ri = p.radius[i];
      const std::size_t before = jl.size();
      for (int q = 0; q < m; ++q) {
        Index s = cell_start_[neigh[q]];
        if (sorted) {
          if (neigh[q] < ci) continue;           // met from the other side
          if (neigh[q] == ci) s = static_cast<Index>(i + 1);  // storage == order_ in sorted mode
        }
        for (; s < cell_start_[neigh[q] + 1]; ++s) {
          const Index j = order_[s];
          if (!sorted && j <= i) continue;
          Vec3 d = p.x[j] - xi;
          const std::uint8_t code = per_cell_image ? neigh_image[q] : box.image_code(d);
          if (code != PeriodicBox::kNoShift) d += box.shift[code];
          const double reach = ri + p.radius[j] + extra;
          if (d.squaredNorm() < reach * reach) {
            jl.push_back(j);
            il.push_back(code);
          }
        }
      }
      count[i + 1] = static_cast<Index>(jl.size() - before);
    }
  }
  out.start.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) out.start[i + 1] = out.start[i] + count[i + 1];
  out.j.clear();
  out.image.clear();
  out.j.reserve(out.start[n]);
  out.image.reserve(out.start[n]);
  for (int t = 0; t < threads; ++t) {  // thread chunks are consecutive ranges of i
    out.j.insert(out.j.end(), js[t].begin(), js[t].end());
    out.image.insert(out.image.end(), imgs[t].begin(), imgs[t].end());
  }
}

void build_pairs_brute_force(const ParticleStore& p, const PeriodicBox& box, double extra, PairList& out) {
  const std::size_t n = p.size();
  out.start.assign(n + 1, 0);
  out.j.clear();
  out.image.clear();
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t j = i + 1; j < n; ++j) {
      Vec3 d = p.x[j] - p.x[i];
      const std::uint8_t code = box.image_code(d);
      d += box.shift[code];
      const double reach = p.radius[i] + p.radius[j] + extra;
      if (d.squaredNorm() < reach * reach) {
        out.j.push_back(static_cast<Index>(j));
        out.image.push_back(code);
      }
    }
    out.start[i + 1] = static_cast<Index>(out.j.size());
  }
}

void transfer_history(const PairList& old, const std::vector<Index>& new_to_old, int threads, PairList& fresh) {
  if (old.history.touching.empty()) return;
  const std::size_t n = fresh.start.size() - 1;
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    for (Index k = fresh.start[i]; k < fresh.start[i + 1]; ++k) {
      const Index a = new_to_old[i], b = new_to_old[fresh.j[k]];
      const Index owner = std::min(a, b), other = std::max(a, b);
      if (owner + 1 >= old.start.size()) continue;
      for (Index m = old.start[owner]; m < old.start[owner + 1]; ++m) {
        if (old.j[m] != other) continue;
        if (old.history.touching[m]) fresh.history.copy_from(old.history, m, k, a > b);
        break;
      }
    }
  }
}

void transfer_history(const WallList& old, const std::vector<Index>& new_to_old, std::size_t old_count,
                      WallList& fresh) {
  if (old.history.touching.empty()) return;
  std::vector<std::int64_t> slot(old_count, -1);
  for (std::size_t m = 0; m < old.size(); ++m)
    if (old.history.touching[m]) slot[old.particle[m]] = static_cast<std::int64_t>(m);
  for (std::size_t k = 0; k < fresh.size(); ++k) {
    const std::int64_t m = slot[new_to_old[fresh.particle[k]]];
    if (m >= 0) fresh.history.copy_from(old.history, static_cast<std::size_t>(m), k, false);
  }
}

}  // namespace recoat::detail
