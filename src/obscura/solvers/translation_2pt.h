#pragma once

#include <array>

#include <Eigen/Core>

namespace obscura {

// The translation t of a world-to-camera pose whose rotation R is known, from two bearings
// and their world points: bearings[i] ~ R points[i] + t. Each correspondence gives the two
// independent rows of [b]x t = -[b]x R X; the four are solved in the least-squares sense,
// which is exact for noise-free data. Returns false when the bearings are parallel (the
// depth along them is then free). No heap allocation.
bool translation_2pt(const Eigen::Matrix3d& rotation, const std::array<Eigen::Vector3d, 2>& bearings,
                     const std::array<Eigen::Vector3d, 2>& points, Eigen::Vector3d* translation);

}  // namespace obscura
