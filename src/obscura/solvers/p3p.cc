#include "obscura/solvers/p3p.h"

#include <cmath>

#include <Eigen/Geometry>

#include "obscura/solvers/univariate.h"

namespace obscura {
namespace {

// The cofactor matrix of a symmetric matrix (itself symmetric): det(A) = A.row(0) ·
// cof.row(0), and tr(cof(A) B) is the mixed term of det(A + γ B).
Eigen::Matrix3d symmetric_cofactor(const Eigen::Matrix3d& A) {
  Eigen::Matrix3d c;
  c(0, 0) = A(1, 1) * A(2, 2) - A(1, 2) * A(1, 2);
  c(1, 1) = A(0, 0) * A(2, 2) - A(0, 2) * A(0, 2);
  c(2, 2) = A(0, 0) * A(1, 1) - A(0, 1) * A(0, 1);
  c(0, 1) = c(1, 0) = A(0, 2) * A(1, 2) - A(0, 1) * A(2, 2);
  c(0, 2) = c(2, 0) = A(0, 1) * A(1, 2) - A(0, 2) * A(1, 1);
  c(1, 2) = c(2, 1) = A(0, 1) * A(0, 2) - A(0, 0) * A(1, 2);
  return c;
}

}  // namespace

int p3p(const std::array<Eigen::Vector3d, 3>& y, const std::array<Eigen::Vector3d, 3>& x,
        std::array<PoseMatrix, 4>* poses) {
  // Depths λ satisfy |λi yi - λj yj|² = |xi - xj|²:  λi² + λj² - 2 bij λi λj = aij.
  const double b12 = y[0].dot(y[1]), b13 = y[0].dot(y[2]), b23 = y[1].dot(y[2]);
  const Eigen::Vector3d d12 = x[0] - x[1], d13 = x[0] - x[2];
  const double a12 = d12.squaredNorm(), a13 = d13.squaredNorm(), a23 = (x[1] - x[2]).squaredNorm();

  // World side of the pose recovery, X = [d12, d13, n] with n = d12 × d13, inverted in
  // closed form: det X = |n|², rows of X⁻¹ are d13 × n, n × d12 and n over it. The test on
  // |n|² / (a12 a13) = sin² of the angle between d12 and d13 rejects collinear points.
  const Eigen::Vector3d n = d12.cross(d13);
  const double det_X = n.squaredNorm();
  if (!(det_X > 1e-10 * a12 * a13)) return 0;
  Eigen::Matrix3d X_inverse;
  X_inverse.row(0) = d13.cross(n) / det_X;
  X_inverse.row(1) = n.cross(d12) / det_X;
  X_inverse.row(2) = n / det_X;

  // Two homogeneous conics Λᵀ D Λ = 0 with the same real solutions:
  // D1 = a23 M12 - a12 M23 and D2 = a23 M13 - a13 M23.
  Eigen::Matrix3d D1, D2;
  D1 << a23, -a23 * b12, 0, -a23 * b12, a23 - a12, a12 * b23, 0, a12 * b23, -a12;
  D2 << a23, 0, -a23 * b13, 0, -a13, a13 * b23, -a23 * b13, a13 * b23, a23 - a13;

  // A degenerate member D0 = D1 + γ D2 of the pencil: det(D0) = 0 is a cubic in γ. Each
  // real root gives a line pair through all (real) solutions; take the one whose pair of
  // lines is best conditioned (nonzero eigenvalues largest and of opposite sign).
  const Eigen::Matrix3d C1 = symmetric_cofactor(D1), C2 = symmetric_cofactor(D2);
  double gammas[3];
  const int num_gammas = solve_cubic_real(D2.row(0).dot(C2.row(0)), C2.cwiseProduct(D1).sum(), C1.cwiseProduct(D2).sum(),
                                          D1.row(0).dot(C1.row(0)), gammas);
  double gamma = 0, best_quality = 0;
  for (int i = 0; i < num_gammas; ++i) {
    const Eigen::Matrix3d D0 = D1 + gammas[i] * D2;
    const double minors = D0(0, 0) * D0(1, 1) - D0(0, 1) * D0(0, 1) + D0(0, 0) * D0(2, 2) - D0(0, 2) * D0(0, 2) +
                          D0(1, 1) * D0(2, 2) - D0(1, 2) * D0(1, 2);
    const double quality = -minors / D0.squaredNorm();  // -σ1σ2 / (σ1² + σ2²) <= 1/2
    if (quality > best_quality) {
      best_quality = quality;
      gamma = gammas[i];
    }
  }
  if (!(best_quality > 1e-12)) return 0;
  const Eigen::Matrix3d D0 = D1 + gamma * D2;

  // D0 = σ1 e1 e1ᵀ + σ2 e2 e2ᵀ with σ1 σ2 < 0, |σ1| >= |σ2|. Its principal minors are
  // σ1 σ2 e3ᵢ², the diagonal of adj(D0) = σ1 σ2 e3 e3ᵀ: the column of the adjugate with
  // the largest one (a cross product of two rows) spans the null space best.
  const double trace = D0.trace();
  const Eigen::Vector3d principal_minors(D0(1, 1) * D0(2, 2) - D0(1, 2) * D0(1, 2), D0(0, 0) * D0(2, 2) - D0(0, 2) * D0(0, 2),
                                         D0(0, 0) * D0(1, 1) - D0(0, 1) * D0(0, 1));
  const double minors = principal_minors.sum();
  const double root = std::sqrt(trace * trace - 4 * minors);
  double sigma1 = 0.5 * (trace + root), sigma2 = 0.5 * (trace - root);
  if (std::abs(sigma2) > std::abs(sigma1)) std::swap(sigma1, sigma2);
  int k;
  principal_minors.cwiseAbs().maxCoeff(&k);
  const Eigen::Vector3d e3 = D0.row((k + 1) % 3).cross(D0.row((k + 2) % 3)).normalized();
  // D0 - σ2 (I - e3 e3ᵀ) = (σ1 - σ2) e1 e1ᵀ: its column with the largest diagonal entry
  // (in magnitude: σ1 may be the negative one) is e1 scaled.
  const Eigen::Matrix3d rank_one = D0 - sigma2 * (Eigen::Matrix3d::Identity() - e3 * e3.transpose());
  int j;
  rank_one.diagonal().cwiseAbs().maxCoeff(&j);
  const Eigen::Vector3d e1 = rank_one.col(j).normalized();
  const Eigen::Vector3d e2 = e3.cross(e1);
  const double s = std::sqrt(-sigma2 / sigma1);

  // On the plane with normal e1 ∓ s e2, D1 and D2 agree up to the factor -γ; use the one
  // that does not vanish there.
  const Eigen::Matrix3d& D = std::abs(gamma) > 1 ? D1 : D2;
  Eigen::Matrix3d M_sum;
  M_sum << 2, -b12, -b13, -b12, 2, -b23, -b13, -b23, 2;
  const double a_sum = a12 + a13 + a23;

  int count = 0;
  for (const double sign : {1.0, -1.0}) {
    // The plane is spanned by e3 and m = s e1 ± e2; Λ = α e3 + β m.
    const Eigen::Vector3d m = s * e1 + sign * e2;
    const Eigen::Vector3d De3 = D * e3;
    const double A = e3.dot(De3), B = m.dot(De3), C = m.dot(D * m);
    const double discriminant = B * B - A * C;
    if (discriminant < 0) continue;
    // A r² + 2 B r + C = 0 in r = α/β, in the form free of cancellation and division.
    const double q = -(B + std::copysign(std::sqrt(discriminant), B));
    const Eigen::Vector3d directions[2] = {q * e3 + A * m, C * e3 + q * m};
    for (const Eigen::Vector3d& direction : directions) {
      const double norm = direction.dot(M_sum * direction);
      if (!(norm > 0)) continue;
      const double mu = std::copysign(std::sqrt(a_sum / norm), direction.sum());
      Eigen::Vector3d lambda = mu * direction;
      if (!(lambda.minCoeff() > 0)) continue;

      // Newton on the three distance equations removes the error of the factorisation.
      for (int iteration = 0; iteration < 3; ++iteration) {
        const double l1 = lambda[0], l2 = lambda[1], l3 = lambda[2];
        const Eigen::Vector3d residual(l1 * l1 + l2 * l2 - 2 * b12 * l1 * l2 - a12,
                                       l1 * l1 + l3 * l3 - 2 * b13 * l1 * l3 - a13,
                                       l2 * l2 + l3 * l3 - 2 * b23 * l2 * l3 - a23);
        if (residual.cwiseAbs().maxCoeff() <= 1e-15 * a_sum) break;
        // Half the Jacobian, [j00 j01 0; j10 0 j12; 0 j21 j22]: solved by its adjugate.
        const double j00 = l1 - b12 * l2, j01 = l2 - b12 * l1, j10 = l1 - b13 * l3, j12 = l3 - b13 * l1,
                     j21 = l2 - b23 * l3, j22 = l3 - b23 * l2;
        const double det_J = -j00 * j12 * j21 - j01 * j10 * j22;
        if (!(std::abs(det_J) > 0)) break;
        const double step = 0.5 / det_J;
        lambda[0] -= step * (-j12 * j21 * residual[0] - j01 * j22 * residual[1] + j01 * j12 * residual[2]);
        lambda[1] -= step * (-j10 * j22 * residual[0] + j00 * j22 * residual[1] - j00 * j12 * residual[2]);
        lambda[2] -= step * (j10 * j21 * residual[0] - j00 * j21 * residual[1] - j01 * j10 * residual[2]);
      }
      if (!(lambda.minCoeff() > 0)) continue;

      const Eigen::Vector3d c1 = lambda[0] * y[0], c2 = lambda[1] * y[1], c3 = lambda[2] * y[2];
      Eigen::Matrix3d Y;
      Y.col(0) = c1 - c2;
      Y.col(1) = c1 - c3;
      Y.col(2) = Y.col(0).cross(Y.col(1));
      PoseMatrix& pose = (*poses)[count];
      pose.R = Y * X_inverse;
      pose.t = c1 - pose.R * x[0];
      if (!pose.R.allFinite() || !pose.t.allFinite()) continue;
      ++count;
      if (count == 4) return count;
    }
  }
  return count;
}

}  // namespace obscura
