#pragma once
// Recoating beds small enough for the engine tests, with the paper's reference powder (gamma_0)
// and blade speed (10 mm/s).
#include "recoat/recoating.hpp"

namespace recoat::test {

// 1 x 0.3 mm, t0 = 100 um, 1,300 particles: a layer with a measurable window (test_recoating).
inline RecoatingSpec small_bed() {
  RecoatingSpec s;
  s.bed_length = 1e-3;
  s.reservoir_length = 1e-3;
  s.bed_width = 0.3e-3;
  s.nominal_thickness = 100e-6;
  s.overflow_length = 0.5e-3;
  s.particles = 1300;
  s.window_x0 = 0.2e-3;
  s.window_x1 = 0.8e-3;
  return s;
}

// 0.6 x 0.2 mm, 500 particles, one thread: the whole process in a few seconds, for tests that
// run it several times (settled beds, checkpoints).
inline RecoatingSpec tiny_bed() {
  RecoatingSpec s;
  s.bed_length = 0.6e-3;
  s.reservoir_length = 0.6e-3;
  s.bed_width = 0.2e-3;
  s.nominal_thickness = 100e-6;
  s.overflow_length = 0.3e-3;
  s.particles = 500;
  s.window_x0 = 0.1e-3;
  s.window_x1 = 0.5e-3;
  s.options.threads = 1;
  return s;
}

}  // namespace recoat::test
