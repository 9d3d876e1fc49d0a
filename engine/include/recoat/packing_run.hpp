#pragma once
// The `packing` scene kind: pour particles of the size distribution into a box periodic in x and
// y onto a substrate, let them settle, and report the packing fraction against height and the
// bulk packing fraction (the middle half of the bed, away from floor and surface).
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "recoat/powder.hpp"
#include "recoat/recoating.hpp"  // paper_reference_law
#include "recoat/simulation.hpp"

namespace recoat {

struct PackingSpec {
  SizeDistribution size_distribution;
  std::uint64_t seed = 1;
  Material material;
  std::size_t particles = 5000;
  ContactLaw particle_particle = paper_reference_law();
  std::optional<ContactLaw> particle_substrate;  // default: copies particle_particle
  double box_length = 1e-3, box_width = 1e-3;    // periodic x and y extents [m]
  double settle_speed = 2e-3;                    // settled when the rms speed is below [m/s]
  double max_settle_time = 0.3;                  // [s]
  double bin_height = 25e-6;                     // packing-fraction profile resolution [m]
  SimulationOptions options;
};

struct PackingResult {
  struct Bin {
    double z_min = 0, z_max = 0, packing_fraction = 0;  // z above the substrate [m]
  };
  std::vector<Bin> profile;
  double bulk_packing_fraction = 0;  // over [bed_height/4, 3 bed_height/4]
  double bed_height = 0;             // 95th percentile of the particle tops [m]
  double coordination_number = 0;
  std::vector<std::string> warnings;
  ParticleSnapshot particles;
  std::vector<Wall> walls;  // the substrate
  Domain domain;
  std::uint64_t steps = 0;
  double time_step = 0, simulated_time = 0;
  int threads = 0;
};

std::vector<FieldError> validate(const PackingSpec& spec);
// The settle's time step and upper bounds of its steps and simulated time. Validates the spec.
RunPlan plan_packing(const PackingSpec& spec);
// progress(fraction) returning false cancels (throws Cancelled).
PackingResult run_packing(const PackingSpec& spec, const std::function<bool(double)>& progress = {});

}  // namespace recoat
