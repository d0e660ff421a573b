#include "obscura/estimators/sampson_error.h"

#include <cmath>
#include <limits>

namespace obscura {

double squared_sampson(const Eigen::Matrix3d& E, const SampsonWeights& weights, const Eigen::Vector3d& first,
                       const Eigen::Vector3d& second, SampsonTerms* terms) {
  const Eigen::Vector3d E_first = E * first;
  const Eigen::Vector3d Et_second = E.transpose() * second;
  const double c = second.dot(E_first);
  const double g = weights.second_x * E_first.x() * E_first.x() + weights.second_y * E_first.y() * E_first.y() +
                   weights.first_x * Et_second.x() * Et_second.x() + weights.first_y * Et_second.y() * Et_second.y();
  if (!(g > 0)) return std::numeric_limits<double>::infinity();
  if (terms) *terms = {c, g};
  return c * c / g;
}

Eigen::Matrix<double, 1, 6> sampson_residual_jacobian(const Eigen::Matrix3d& E, const Eigen::Matrix3d (&dE)[6],
                                                      const SampsonWeights& weights, const Eigen::Vector3d& first,
                                                      const Eigen::Vector3d& second, const SampsonTerms& terms) {
  // r = c / √g: dr = dc / √g - r dg / (2 g), with dc = secondᵀ dE first and
  // dg = 2 Σ w (E first)_k (dE first)_k + 2 Σ w (Eᵀ second)_k (dEᵀ second)_k over k = x, y.
  const Eigen::Vector3d E_first = E * first;
  const Eigen::Vector3d Et_second = E.transpose() * second;
  const double inverse_sqrt_g = 1.0 / std::sqrt(terms.gradient2);
  const double r = terms.residual * inverse_sqrt_g;
  Eigen::Matrix<double, 1, 6> J;
  for (int k = 0; k < 6; ++k) {
    const Eigen::Vector3d dE_first = dE[k] * first;
    const Eigen::Vector3d dEt_second = dE[k].transpose() * second;
    const double dc = second.dot(dE_first);
    const double dg = 2 * (weights.second_x * E_first.x() * dE_first.x() + weights.second_y * E_first.y() * dE_first.y() +
                           weights.first_x * Et_second.x() * dEt_second.x() +
                           weights.first_y * Et_second.y() * dEt_second.y());
    J[k] = dc * inverse_sqrt_g - 0.5 * r * dg / terms.gradient2;
  }
  return J;
}

}  // namespace obscura
