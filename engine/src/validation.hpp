#pragma once
#include "recoat/scene.hpp"

namespace recoat::detail {

// 0.2 * sqrt(m_min / k_N,max) over the scene's particles and interaction classes [S, eq. 2].
double critical_time_step(const Scene& scene);
// The Verlet skin the options select (half the smallest radius by default) [m].
double effective_skin(const Scene& scene, const SimulationOptions& options);

}  // namespace recoat::detail
