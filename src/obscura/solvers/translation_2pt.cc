#include "obscura/solvers/translation_2pt.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>

namespace obscura {

bool translation_2pt(const Eigen::Matrix3d& rotation, const std::array<Eigen::Vector3d, 2>& bearings,
                     const std::array<Eigen::Vector3d, 2>& points, Eigen::Vector3d* translation) {
  const Eigen::Vector3d b0 = bearings[0].normalized(), b1 = bearings[1].normalized();
  if (b0.cross(b1).squaredNorm() < 1e-20) return false;
  // Σ [b]xᵀ[b]x = Σ (I − b bᵀ) for unit b; the right side is Σ (I − b bᵀ)(−R X).
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (const auto& [b, X] : {std::pair{b0, points[0]}, std::pair{b1, points[1]}}) {
    const Eigen::Matrix3d projector = Eigen::Matrix3d::Identity() - b * b.transpose();
    normal += projector;
    rhs -= projector * (rotation * X);
  }
  *translation = normal.ldlt().solve(rhs);
  return translation->allFinite();
}

}  // namespace obscura
