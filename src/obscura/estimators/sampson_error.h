#pragma once

#include <Eigen/Core>

namespace obscura {

// Sampson's first-order distance of a correspondence to the epipolar constraint
// secondᵀ E first = 0 (normalized coordinates (x, y, 1)), measured in pixels: the gradient
// of c = secondᵀ E first is taken with respect to pixel coordinates, whose scale per axis
// of each image is given as 1 / f².
struct SampsonWeights {
  double first_x, first_y, second_x, second_y;
};

// The parts of the error: residual c = secondᵀ E first and squared gradient norm g.
struct SampsonTerms {
  double residual = 0;
  double gradient2 = 0;
};

// c² / g; infinite where the epipolar geometry is undefined (g = 0). `terms` receives c and g.
double squared_sampson(const Eigen::Matrix3d& E, const SampsonWeights& weights, const Eigen::Vector3d& first,
                       const Eigen::Vector3d& second, SampsonTerms* terms = nullptr);

// The derivative of the signed residual r = c / √g with respect to six pose parameters,
// given the derivatives dE[k] of E with respect to them and the terms squared_sampson
// returned for this correspondence (g > 0).
Eigen::Matrix<double, 1, 6> sampson_residual_jacobian(const Eigen::Matrix3d& E, const Eigen::Matrix3d (&dE)[6],
                                                      const SampsonWeights& weights, const Eigen::Vector3d& first,
                                                      const Eigen::Vector3d& second, const SampsonTerms& terms);

}  // namespace obscura
