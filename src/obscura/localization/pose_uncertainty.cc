#include "obscura/localization/pose_uncertainty.h"

#include <cmath>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>

#include "obscura/geometry/skew.h"

namespace obscura {
namespace {

using Matrix23d = Eigen::Matrix<double, 2, 3>;
using Matrix26d = Eigen::Matrix<double, 2, 6>;

// d(pixel)/d(point in camera coordinates) by central differences, so that every camera
// model's distortion is included without a Jacobian per model.
Matrix23d projection_jacobian(const Camera& camera, const Eigen::Vector3d& in_camera) {
  Matrix23d jacobian;
  const double step = 1e-6 * std::max(1.0, in_camera.norm());
  for (int k = 0; k < 3; ++k) {
    Eigen::Vector3d plus = in_camera, minus = in_camera;
    plus[k] += step;
    minus[k] -= step;
    jacobian.col(k) = (camera.project(plus) - camera.project(minus)) / (2 * step);
  }
  return jacobian;
}

// The largest eigenvalue of a symmetric 3x3 block and its eigenvector.
std::pair<double, Eigen::Vector3d> largest_eigen(const Eigen::Matrix3d& block) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(block);
  return {std::max(0.0, solver.eigenvalues()(2)), solver.eigenvectors().col(2)};
}

}  // namespace

double PoseUncertainty::position_sigma() const {
  return std::sqrt(largest_eigen(covariance.bottomRightCorner<3, 3>()).first);
}

double PoseUncertainty::orientation_sigma_deg() const {
  return std::sqrt(largest_eigen(covariance.topLeftCorner<3, 3>()).first) * 180.0 / M_PI;
}

Eigen::Vector3d PoseUncertainty::least_determined_direction() const {
  return largest_eigen(covariance.bottomRightCorner<3, 3>()).second;
}

double PoseUncertainty::squared_position_mahalanobis(const Eigen::Vector3d& offset) const {
  return offset.dot(covariance.bottomRightCorner<3, 3>().ldlt().solve(offset));
}

std::optional<PoseUncertainty> pose_uncertainty(const Camera& query_camera, const Rigid3d& cam_from_world,
                                                const std::vector<QueryPoint3D>& points,
                                                const std::vector<PosedReference>& references,
                                                double max_reprojection_error_px) {
  const Eigen::Matrix3d rotation = cam_from_world.rotation_matrix();
  const double max_error2 = max_reprojection_error_px * max_reprojection_error_px;
  PoseUncertainty::Matrix6d information = PoseUncertainty::Matrix6d::Zero();
  double weighted_squared_residuals = 0;
  int degrees_of_freedom = -6;
  int num_points = 0;
  for (const QueryPoint3D& point : points) {
    const Eigen::Vector3d in_query = cam_from_world * point.point;
    if (!(in_query.z() > 0)) continue;
    const Eigen::Vector2d residual = query_camera.project(in_query) - point.query_point;
    if (!(residual.squaredNorm() < max_error2)) continue;

    // The point's information from its reference observations (unit pixel noise).
    Eigen::Matrix3d point_information = Eigen::Matrix3d::Zero();
    double reference_squared_residuals = 0;
    bool in_front = true;
    for (size_t r = 0; r < point.references.size() && in_front; ++r) {
      const PosedReference& reference = references[point.references[r]];
      const Eigen::Vector3d in_reference = reference.cam_from_world * point.point;
      in_front = in_reference.z() > 0;
      if (!in_front) break;
      const Matrix23d jacobian =
          projection_jacobian(*reference.camera, in_reference) * reference.cam_from_world.rotation_matrix();
      point_information += jacobian.transpose() * jacobian;
      reference_squared_residuals += (reference.camera->project(in_reference) - point.reference_points[r]).squaredNorm();
    }
    if (!in_front || point.references.size() < 2) continue;
    const Eigen::FullPivLU<Eigen::Matrix3d> point_lu(point_information);
    if (!point_lu.isInvertible()) continue;
    const Eigen::Matrix3d point_covariance = point_lu.inverse();

    // The query residual's Jacobians: x = R (X - c), perturbed as R <- exp([ω]×) R.
    const Matrix23d projection = projection_jacobian(query_camera, in_query);
    Matrix26d pose_jacobian;
    pose_jacobian.leftCols<3>() = -projection * skew(in_query);
    pose_jacobian.rightCols<3>() = -projection * rotation;
    const Matrix23d point_jacobian = projection * rotation;
    // The residual's covariance (unit pixel noise): the query's own noise and the point's.
    const Eigen::Matrix2d residual_covariance =
        Eigen::Matrix2d::Identity() + point_jacobian * point_covariance * point_jacobian.transpose();
    const Eigen::Matrix2d weight = residual_covariance.inverse();
    information += pose_jacobian.transpose() * weight * pose_jacobian;
    weighted_squared_residuals += residual.dot(weight * residual) + reference_squared_residuals;
    degrees_of_freedom += 2 + 2 * static_cast<int>(point.references.size()) - 3;
    ++num_points;
  }
  if (num_points < 4 || degrees_of_freedom <= 0) return std::nullopt;
  const Eigen::SelfAdjointEigenSolver<PoseUncertainty::Matrix6d> eigen(information);
  // Relative to the strongest direction: a direction a million times weaker is undetermined.
  if (!(eigen.eigenvalues()(0) > 1e-12 * eigen.eigenvalues()(5))) return std::nullopt;
  PoseUncertainty uncertainty;
  uncertainty.num_points = num_points;
  const double variance = weighted_squared_residuals / degrees_of_freedom;
  uncertainty.pixel_sigma = std::sqrt(variance);
  uncertainty.covariance = variance * eigen.eigenvectors() * eigen.eigenvalues().cwiseInverse().asDiagonal() *
                           eigen.eigenvectors().transpose();
  return uncertainty;
}

}  // namespace obscura
