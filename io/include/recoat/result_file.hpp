#pragma once
// result.h5: fields, final particles, stage snapshots, the spec and units, chunked and
// compressed; with XDMF sidecars in the layouts Debian's ParaView 5.11 opens in all three of its XDMF
// readers (checked in pvbatch by tests/runner/test_results.py):
//   result-particles.xmf  temporal collection of Polyvertex grids, one per snapshot
//   result-walls.xmf      the walls (piston, bed walls and floor, blade) at the same times, one
//                         hexahedron cell per wall with a wall_id cell array
//   result-profile.xmf, result-packing.xmf  z_int, Phi_t and Phi_t0 on a one-cell-thick 3DCoRectMesh
#include <filesystem>
#include <string>

#include "recoat/custom_run.hpp"
#include "recoat/recoating.hpp"

namespace recoat {

// Writes dir/result.h5 and the sidecars, each through a temporary name renamed at the end.
void write_result_files(const std::filesystem::path& dir, const RecoatingResult& result, const std::string& spec_json);

// The `custom` kind's trajectory: dir/trajectory.h5 with one /particles/step_NNNN group per
// frame (and /walls/step_NNNN), dir/trajectory-particles.xmf and, if the scene has walls,
// dir/trajectory-walls.xmf.
void write_trajectory_files(const std::filesystem::path& dir, const CustomResult& result, const std::string& spec_json);

// The final particles of a result.h5 (or the last frame of a trajectory.h5): centres and radii.
void read_particles_h5(const std::filesystem::path& file, std::vector<Vec3>& centres, std::vector<double>& radii);

}  // namespace recoat
