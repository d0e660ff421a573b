#pragma once

#include <Eigen/Core>

#include "obscura/geometry/pose_matrix.h"
#include "obscura/geometry/skew.h"

namespace obscura {

// The derivatives every 6-DoF query pose refinement needs, for the step (ω, δt) of
// apply_pose_step (pose_refinement.h): R <- exp([ω]×) R, t <- t + δt.

// The essential matrix of the query with a reference of known pose, x_qᵀ E x_r = 0, E =
// [t]× R for query_from_ref, and with `with_derivatives` dE/d(ω, δt): the relative pose
// moves by dR = [ω]× R, dt = δt + [R t_ref]× ω, and dE = [dt]× R + [t]× dR.
struct PosedEssential {
  PoseMatrix query_from_ref;
  Eigen::Matrix3d E;
  Eigen::Matrix3d dE[6];
};

inline PosedEssential posed_essential(const PoseMatrix& query_from_world, const PoseMatrix& ref_from_world,
                                      bool with_derivatives) {
  PosedEssential result;
  result.query_from_ref = query_from_world * ref_from_world.inverse();
  const PoseMatrix& relative = result.query_from_ref;
  result.E = skew(relative.t) * relative.R;
  if (with_derivatives) {
    const Eigen::Vector3d u = relative.R * ref_from_world.t;
    const Eigen::Matrix3d t_cross = skew(relative.t);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d axis = Eigen::Vector3d::Unit(k);
      result.dE[k] = skew(u.cross(axis)) * relative.R + t_cross * skew(axis) * relative.R;
      result.dE[3 + k] = skew(axis) * relative.R;
    }
  }
  return result;
}

// d(pixel)/d(ω, δt) of a pinhole projection (fx, fy) of the point x = R X + t, given
// `rotated` = R X: d(pixel)/d(x) · [-[R X]×, I].
inline Eigen::Matrix<double, 2, 6> pinhole_reprojection_jacobian(const Eigen::Vector3d& rotated, const Eigen::Vector3d& x,
                                                                 double fx, double fy) {
  const double inverse_z = 1.0 / x.z();
  const double u = x.x() * inverse_z, v = x.y() * inverse_z;
  Eigen::Matrix<double, 2, 3> projection;
  projection << fx * inverse_z, 0, -fx * u * inverse_z, 0, fy * inverse_z, -fy * v * inverse_z;
  Eigen::Matrix<double, 2, 6> jacobian;
  jacobian.leftCols<3>() = projection * -skew(rotated);
  jacobian.rightCols<3>() = projection;
  return jacobian;
}

}  // namespace obscura
