#include "obscura/solvers/essential_decomposition.h"

#include <cmath>

#include <Eigen/Geometry>

#include "obscura/geometry/skew.h"

namespace obscura {

void decompose_essential(const Eigen::Matrix3d& essential, std::array<Eigen::Matrix3d, 2>* rotations, Eigen::Vector3d* t) {
  // Scale E to singular values (1, 1, 0), the scale of [t]× R with |t| = 1.
  const Eigen::Matrix3d E = essential * (std::sqrt(2.0) / essential.norm());
  // Eᵀ t = 0: t is orthogonal to every column of E; take the best-conditioned cross product.
  const Eigen::Vector3d c01 = E.col(0).cross(E.col(1));
  const Eigen::Vector3d c02 = E.col(0).cross(E.col(2));
  const Eigen::Vector3d c12 = E.col(1).cross(E.col(2));
  Eigen::Vector3d direction = c01;
  if (c02.squaredNorm() > direction.squaredNorm()) direction = c02;
  if (c12.squaredNorm() > direction.squaredNorm()) direction = c12;
  *t = direction.normalized();
  // With E = ±[t]× R: cof(E) = t tᵀ R and [t]× E = ±(t tᵀ - I) R, so
  // R = cof(E) ∓ [t]× E (Horn, "Recovering baseline and orientation from essential
  // matrix", 1990). The two signs give the twisted pair.
  Eigen::Matrix3d cofactor;
  cofactor.row(0) = E.row(1).cross(E.row(2));
  cofactor.row(1) = E.row(2).cross(E.row(0));
  cofactor.row(2) = E.row(0).cross(E.row(1));
  const Eigen::Matrix3d tE = skew(*t) * E;
  (*rotations)[0] = cofactor - tE;
  (*rotations)[1] = cofactor + tE;
}

int relative_poses_from_essential(const Eigen::Matrix3d& E, const Eigen::Vector3d* x1, const Eigen::Vector3d* x2,
                                  int num_points, std::array<PoseMatrix, 4>* poses) {
  std::array<Eigen::Matrix3d, 2> rotations;
  Eigen::Vector3d t;
  decompose_essential(E, &rotations, &t);
  int count = 0;
  for (const Eigen::Matrix3d& R : rotations) {
    for (const double sign : {1.0, -1.0}) {
      const Eigen::Vector3d signed_t = sign * t;
      bool valid = true;
      for (int i = 0; i < num_points && valid; ++i) valid = in_front_of_both(R, signed_t, x1[i], x2[i]);
      if (valid) (*poses)[count++] = PoseMatrix(R, signed_t);
    }
  }
  return count;
}

}  // namespace obscura
