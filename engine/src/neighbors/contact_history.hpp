#pragma once
// Per-contact history, parallel to a pair or wall list: the tangential spring and, for the
// rolling spring law, the rolling spring. Only the arrays a law needs are allocated.
#include <cstdint>
#include <vector>

#include "recoat/vec.hpp"

namespace recoat::detail {

struct ContactHistory {
  std::vector<Vec3> xi_t, xi_r;
  std::vector<std::uint8_t> stick_t, stick_r;
  std::vector<std::uint8_t> touching;  // 1 while the pair is in contact (history non-trivial)
  bool tangential = false, rolling = false;

  void reset_layout(std::size_t n, bool with_tangential, bool with_rolling) {
    tangential = with_tangential;
    rolling = with_rolling;
    touching.assign(n, 0);
    xi_t.assign(tangential ? n : 0, Vec3::Zero());
    stick_t.assign(tangential ? n : 0, 1);
    xi_r.assign(rolling ? n : 0, Vec3::Zero());
    stick_r.assign(rolling ? n : 0, 1);
  }
  // Sizes the arrays for n entries and leaves their values to the caller (every entry must be
  // written, e.g. by clear(k) or copy_from): no fill pass over a reused buffer.
  void resize_layout(std::size_t n, bool with_tangential, bool with_rolling) {
    tangential = with_tangential;
    rolling = with_rolling;
    touching.resize(n);
    xi_t.resize(tangential ? n : 0);
    stick_t.resize(tangential ? n : 0);
    xi_r.resize(rolling ? n : 0);
    stick_r.resize(rolling ? n : 0);
  }
  // The first step a pair is out of contact, its history is deleted (docs/model.md section 4).
  void clear(std::size_t k) {
    touching[k] = 0;
    if (tangential) { xi_t[k].setZero(); stick_t[k] = 1; }
    if (rolling) { xi_r[k].setZero(); stick_r[k] = 1; }
  }
  // Copies entry `from` of `old` into entry k; flip reverses the tangential spring (the pair is
  // stored with i and j swapped). The rolling spring is invariant under the swap.
  void copy_from(const ContactHistory& old, std::size_t from, std::size_t k, bool flip) {
    touching[k] = old.touching[from];
    if (tangential && old.tangential) {
      xi_t[k] = flip ? Vec3(-old.xi_t[from]) : old.xi_t[from];
      stick_t[k] = old.stick_t[from];
    }
    if (rolling && old.rolling) {
      xi_r[k] = old.xi_r[from];
      stick_r[k] = old.stick_r[from];
    }
  }
};

// Half list of particle pairs in CSR form: the partners of i are j[start[i] .. start[i+1]),
// each with j > i in storage order and the periodic image code to apply to x_j - x_i.
struct PairList {
  std::vector<std::uint32_t> start;
  std::vector<std::uint32_t> j;
  std::vector<std::uint8_t> image;
  // Per-pair constants, computed at build so the hot loop needs no division or root for them.
  std::vector<double> sqrt_m_eff;  // sqrt(m_i m_j / (m_i + m_j)) [kg^0.5], for the dashpot
  std::vector<double> r_eff;       // R_i R_j / (R_i + R_j) [m]
  ContactHistory history;
  std::size_t size() const { return j.size(); }
};

// Particles near one wall (each at most once), with their contact history.
struct WallList {
  std::vector<std::uint32_t> particle;
  ContactHistory history;
  std::size_t size() const { return particle.size(); }
};

}  // namespace recoat::detail
