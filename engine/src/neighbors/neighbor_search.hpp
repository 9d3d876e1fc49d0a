#pragma once
// Pair search: a cell grid (fast path) and all-pairs (reference). Both list every pair with
// |x_j - x_i| < R_i + R_j + extra, periodic images included, and store it under the lower
// storage index; the cell grid on sorted storage stores pairs across the wrap of a periodic
// slowest axis under the higher one (the partner j < i; forces.hpp gives such partners a band
// of their own).
#include <cstdint>
#include <vector>

#include "neighbors/contact_history.hpp"
#include "particle_store.hpp"
#include "periodic_box.hpp"

namespace recoat::detail {

class CellGrid {
 public:
  // Cells of edge >= min_cell over the box (capped at max_cells in total).
  void setup(const PeriodicBox& box, double min_cell, std::size_t max_cells = 4'000'000);
  // Orders the cells for particles spanning [lo, hi] (which axis varies slowest); true if the
  // order changed. setup() leaves the next call free to choose.
  bool choose_axes(const Vec3& lo, const Vec3& hi);
  // The choice as it stands, and setting it back (a restored state, Simulation::restore_state).
  int slow_axis() const { return slow_; }
  bool axes_chosen() const { return axes_chosen_; }
  void set_axes(int slow, bool chosen);
  // Bins positions; afterwards order() lists storage indices cell by cell.
  void bin(const std::vector<Vec3>& x, const std::vector<Index>& subset);
  const std::vector<Index>& order() const { return order_; }
  std::size_t cell_count() const { return cell_start_.empty() ? 0 : cell_start_.size() - 1; }

  // If the storage is sorted by cell (order() is the identity), only cells of higher index and
  // the rest of i's own cell are scanned: each pair is met once, half the work of a full stencil.
  void build_pairs(const ParticleStore& p, const PeriodicBox& box, double extra, int threads,
                   PairList& out) const;

 private:
  struct CellRun {  // cells first..last (consecutive indices), reached with one image code
    int first, last;
    std::uint8_t code;
  };
  static constexpr std::uint8_t kImagePerPair = 255;  // the pair's own minimum image
  // The cells around ci (only the forward ones if forward_only: higher index, or across the
  // wrap of a periodic slowest axis in +direction) as runs; returns the count.
  int stencil(int ci, bool forward_only, bool per_cell_image, const PeriodicBox& box, CellRun* runs) const;
  int stencil_of(int ci, bool forward_only, bool per_cell_image, const PeriodicBox& box, CellRun* runs) const;
  int cell_of(const Vec3& x) const;
  int linear(const int* c) const;  // cell index of per-axis cell coordinates c[0..2]
  PeriodicBox box_;
  int n_[3] = {1, 1, 1};
  int fast_ = 0, mid_ = 1, slow_ = 2;  // axes by how fast the cell index varies along them
  bool axes_chosen_ = false;
  Vec3 inv_cell_ = Vec3::Ones();
  CellRun interior_[27];  // forward stencil of an interior cell, as offsets (interior_runs_ of them)
  int interior_runs_ = 0;
  std::vector<int> cell_;            // per storage index (of the binned positions)
  std::vector<Index> order_;         // storage indices sorted by cell
  std::vector<Index> cell_start_;    // order_[cell_start_[c] .. cell_start_[c+1]) are in cell c
  mutable std::vector<std::vector<Index>> js_;  // per-chunk scratch of build_pairs, kept for its capacity
  mutable std::vector<std::vector<std::uint8_t>> imgs_;
};

void build_pairs_brute_force(const ParticleStore& p, const PeriodicBox& box, double extra, PairList& out);

// Carries contact history from `old` (built for the storage order before a permutation) into
// `fresh`; new_to_old[k] is the old storage index of new slot k. The pair version writes every
// entry of fresh.history (sized, not filled, by resize_layout); the wall version only copies
// into a cleared history.
void transfer_history(const PairList& old, const std::vector<Index>& new_to_old, int threads, PairList& fresh);
void transfer_history(const WallList& old, const std::vector<Index>& new_to_old, std::size_t old_count,
                      WallList& fresh);

}  // namespace recoat::detail
