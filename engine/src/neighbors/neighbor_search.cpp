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
  axes_chosen_ = false;
  choose_axes(box.lo, box.hi);
  axes_chosen_ = false;  // the first rebuild chooses again, from where the particles are
}

bool CellGrid::choose_axes(const Vec3& lo, const Vec3& hi) {
  // The axis along which the particles span the most cells varies slowest: storage sorted
  // along the cells is then cut by the threads' ranges across the smallest cross-section, so
  // few particles have partners in another thread's range (their data moves between cores
  // every step; a flat bed of 20,000 on 2 threads: 58 ns per particle-step cut along x, 69
  // cut across its height, bench/README.md). A periodic axis counts half: its ranges are cut
  // twice, once more at the wrap. Ties keep z slowest; a change needs a 25 % better score,
  // so a settling bed does not flip between two axes.
  const auto score = [&](int a) {
    if (box_.periodic[a]) return n_[a] >= 3 ? 0.5 * n_[a] : 0.0;
    return std::clamp((hi[a] - lo[a]) * inv_cell_[a], 1.0, static_cast<double>(n_[a]));
  };
  int slow = 2;
  for (int a : {1, 0})
    if (score(a) > score(slow)) slow = a;
  if (axes_chosen_ && (slow == slow_ || score(slow) < 1.25 * score(slow_))) return false;
  set_axes(slow, true);
  return true;
}

void CellGrid::set_axes(int slow, bool chosen) {
  axes_chosen_ = chosen;
  slow_ = slow;
  fast_ = slow_ == 0 ? 1 : 0;
  mid_ = 3 - slow_ - fast_;
  // Every interior cell's forward stencil is the same runs shifted by the cell index: keep
  // those of cell (1, 1, 1) as offsets instead of recomputing them for each cell.
  interior_runs_ = 0;
  if (n_[0] >= 3 && n_[1] >= 3 && n_[2] >= 3) {
    const int c[3] = {1, 1, 1}, ci = linear(c);
    interior_runs_ = stencil_of(ci, true, true, box_, interior_);
    for (int r = 0; r < interior_runs_; ++r) interior_[r].first -= ci, interior_[r].last -= ci;
  }
}

int CellGrid::stencil(int ci, bool forward_only, bool per_cell_image, const PeriodicBox& box, CellRun* runs) const {
  if (forward_only && interior_runs_ > 0) {
    const int f = ci % n_[fast_], m = (ci / n_[fast_]) % n_[mid_], s = ci / (n_[fast_] * n_[mid_]);
    if (f >= 1 && f + 2 <= n_[fast_] && m >= 1 && m + 2 <= n_[mid_] && s >= 1 && s + 2 <= n_[slow_]) {
      for (int r = 0; r < interior_runs_; ++r)
        runs[r] = {interior_[r].first + ci, interior_[r].last + ci, interior_[r].code};
      return interior_runs_;
    }
  }
  return stencil_of(ci, forward_only, per_cell_image, box, runs);
}

int CellGrid::linear(const int* c) const { return c[fast_] + n_[fast_] * (c[mid_] + n_[mid_] * c[slow_]); }

int CellGrid::cell_of(const Vec3& x) const {
  int c[3];
  for (int a = 0; a < 3; ++a) {
    c[a] = static_cast<int>(std::floor((x[a] - box_.lo[a]) * inv_cell_[a]));
    c[a] = std::clamp(c[a], 0, n_[a] - 1);
  }
  return linear(c);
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

int CellGrid::stencil_of(int ci, bool forward_only, bool per_cell_image, const PeriodicBox& box,
                         CellRun* runs) const {
  struct Entry {
    int cell;
    std::uint8_t code;
  } e[27];
  int m = 0;
  int c[3];
  c[fast_] = ci % n_[fast_];
  c[mid_] = (ci / n_[fast_]) % n_[mid_];
  c[slow_] = ci / (n_[fast_] * n_[mid_]);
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
        if (!ok) continue;  // past a non-periodic face
        const int cell = linear(q);
        // Forward: cells of higher index, except across the wrap of a periodic slowest axis,
        // where the last slab owns the pairs with the first (d = +1): the first slab's
        // partners then stay in the first thread's range instead of reaching the last one's.
        // (With < 3 cells along a periodic axis, cells repeat in the stencil: index order only.)
        const bool slow_wrap = per_cell_image && q[slow_] != c[slow_] + d[slow_];
        const bool forward = slow_wrap ? d[slow_] > 0 : cell >= ci;
        if (!forward_only || forward)
          e[m++] = {cell, per_cell_image ? static_cast<std::uint8_t>(code) : kImagePerPair};
      }
  std::sort(e, e + m, [](const Entry& a, const Entry& b) { return a.cell < b.cell; });
  // With < 3 cells along a periodic axis one cell stands for several images: list it once,
  // and each pair finds its own image.
  if (!per_cell_image)
    m = static_cast<int>(std::unique(e, e + m, [](const Entry& a, const Entry& b) { return a.cell == b.cell; }) - e);
  // Runs of consecutive cells with one image code are one contiguous range of order_.
  int r = 0;
  for (int k = 0; k < m; ++k) {
    if (r > 0 && runs[r - 1].last + 1 == e[k].cell && runs[r - 1].code == e[k].code) {
      runs[r - 1].last = e[k].cell;
    } else {
      runs[r++] = {e[k].cell, e[k].cell, e[k].code};
    }
  }
  return r;
}

void CellGrid::build_pairs(const ParticleStore& p, const PeriodicBox& box, double extra, int threads,
                           PairList& out) const {
  const std::size_t n = p.size();
  bool sorted = order_.size() == n;
  for (std::size_t k = 0; sorted && k < n; ++k) sorted = order_[k] == k;
  bool per_cell_image = true;  // with >= 3 cells along every periodic axis
  for (int a = 0; a < 3; ++a) per_cell_image = per_cell_image && (!box.periodic[a] || n_[a] >= 3);
  // Chunks of consecutive i, taken dynamically (dense and sparse regions cost differently),
  // each with its own output; concatenated in chunk order, so the list does not depend on
  // which thread took which chunk.
  constexpr std::size_t kChunk = 256;
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  if (js_.size() < chunks) js_.resize(chunks), imgs_.resize(chunks);
  out.start.assign(n + 1, 0);
  const Vec3* x = p.x.data();
  const double* radius = p.radius.data();

#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (std::size_t chunk = 0; chunk < chunks; ++chunk) {
    const std::size_t i0 = chunk * kChunk, i1 = std::min(n, i0 + kChunk);
    // Local vectors (buffers borrowed from the chunk's slot): adjacent slots' headers share
    // cache lines, and pushing through them from two threads would ping-pong those lines.
    std::vector<Index> jl;
    std::vector<std::uint8_t> il;
    jl.swap(js_[chunk]);
    il.swap(imgs_[chunk]);
    jl.clear();
    il.clear();
    CellRun runs[27];
    int n_runs = 0, run_cell = -1;
    for (std::size_t i = i0; i < i1; ++i) {
      const int ci = cell_[i];
      if (ci < 0) continue;
      // Sorted storage: only cells of higher index and the rest of i's own cell, so each pair
      // is met once. The stencil depends on the cell only, and i runs cell by cell.
      if (ci != run_cell) n_runs = stencil(ci, sorted, per_cell_image, box, runs), run_cell = ci;
      const Vec3 xi = x[i];
      const double ri_extra = radius[i] + extra;
      const std::size_t before = jl.size();
      for (int q = 0; q < n_runs; ++q) {
        const CellRun& run = runs[q];
        const Index e = cell_start_[run.last + 1];
        Index s = sorted && run.first == ci ? static_cast<Index>(i + 1) : cell_start_[run.first];
        if (sorted && run.code != kImagePerPair) {  // the hot case: j = s .. e, one image shift
          const Vec3 xs = xi - box.shift[run.code];
          for (; s < e; ++s) {
            const Vec3 d = x[s] - xs;
            const double reach = ri_extra + radius[s];
            if (d.squaredNorm() < reach * reach) {
              jl.push_back(s);
              il.push_back(run.code);
            }
          }
          continue;
        }
        for (; s < e; ++s) {
          const Index j = sorted ? s : order_[s];
          if (!sorted && j <= i) continue;
          Vec3 d = x[j] - xi;
          const std::uint8_t code = run.code != kImagePerPair ? run.code : box.image_code(d);
          if (code != PeriodicBox::kNoShift) d += box.shift[code];
          const double reach = ri_extra + radius[j];
          if (d.squaredNorm() < reach * reach) {
            jl.push_back(j);
            il.push_back(code);
          }
        }
      }
      out.start[i + 1] = static_cast<Index>(jl.size() - before);
    }
    jl.swap(js_[chunk]);
    il.swap(imgs_[chunk]);
  }
  std::vector<std::size_t> at(chunks + 1, 0);
  for (std::size_t c = 0; c < chunks; ++c) at[c + 1] = at[c] + js_[c].size();
  for (std::size_t i = 0; i < n; ++i) out.start[i + 1] += out.start[i];
  out.j.resize(at[chunks]);
  out.image.resize(at[chunks]);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::size_t c = 0; c < chunks; ++c) {
    std::copy(js_[c].begin(), js_[c].end(), out.j.begin() + at[c]);
    std::copy(imgs_[c].begin(), imgs_[c].end(), out.image.begin() + at[c]);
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
  const std::size_t n = fresh.start.size() - 1;
  const bool any = !old.history.touching.empty();
#pragma omp parallel for num_threads(threads) schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    for (Index k = fresh.start[i]; k < fresh.start[i + 1]; ++k) {
      fresh.history.clear(k);
      if (!any) continue;
      const Index a = new_to_old[i], b = new_to_old[fresh.j[k]];
      // The old list holds the pair under the lower index, or under the higher one across the
      // wrap of a periodic slowest axis (CellGrid::stencil): look under both.
      auto find = [&](Index owner, Index other) -> std::int64_t {
        if (owner + 1 >= old.start.size()) return -1;
        for (Index m = old.start[owner]; m < old.start[owner + 1]; ++m)
          if (old.j[m] == other) return m;
        return -1;
      };
      const Index lo = std::min(a, b), hi = std::max(a, b);
      std::int64_t m = find(lo, hi);
      const bool under_lo = m >= 0;
      if (!under_lo) m = find(hi, lo);
      if (m < 0 || !old.history.touching[m]) continue;
      // The history is oriented from the pair's first particle to its second: flip it when
      // the new pair's first particle (old index a) was the old pair's second.
      const Index old_first = under_lo ? lo : hi;
      fresh.history.copy_from(old.history, static_cast<std::size_t>(m), k, old_first != a);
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
