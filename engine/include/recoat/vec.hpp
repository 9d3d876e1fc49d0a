#pragma once
// Small fixed-size vectors used throughout the engine (Eigen, stack-allocated, no heap).
#include <Eigen/Core>
#include <Eigen/Geometry>  // cross products

namespace recoat {
using Vec3 = Eigen::Vector3d;
}  // namespace recoat
