// Sampson error in pixels: its value where the geometric distance is known, and its
// Jacobian against finite differences of the residual.

#include "obscura/estimators/sampson_error.h"

#include <cmath>

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "obscura/geometry/skew.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

TEST(SampsonError, HalfTheSquaredOffsetAcrossHorizontalEpipolarLines) {
  // A sideways baseline: epipolar lines are rows. A match d pixels off its row is
  // corrected by moving each point d / 2, so the squared error is d² / 2.
  const double f = 1000, d = 3;
  const Eigen::Matrix3d E = skew(Eigen::Vector3d(1, 0, 0));
  const SampsonWeights weights{1 / (f * f), 1 / (f * f), 1 / (f * f), 1 / (f * f)};
  SampsonTerms terms;
  EXPECT_NEAR(squared_sampson(E, weights, Eigen::Vector3d(0.1, 0.2, 1), Eigen::Vector3d(0.3, 0.2 + d / f, 1), &terms),
              d * d / 2, 1e-9);
  EXPECT_GT(terms.gradient2, 0);
  EXPECT_NEAR(squared_sampson(E, weights, Eigen::Vector3d(0.1, 0.2, 1), Eigen::Vector3d(-0.4, 0.2, 1)), 0, 1e-18);
  // No gradient at all (a zero matrix): undefined, infinite.
  EXPECT_TRUE(std::isinf(squared_sampson(Eigen::Matrix3d::Zero(), weights, Eigen::Vector3d(0, 0, 1),
                                         Eigen::Vector3d(0, 0, 1))));
}

TEST(SampsonError, JacobianMatchesFiniteDifferences) {
  Random random(8);
  const SampsonWeights weights{1 / 900.0 / 900.0, 1 / 950.0 / 950.0, 1 / 1200.0 / 1200.0, 1 / 1100.0 / 1100.0};
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Matrix3d R =
        Eigen::AngleAxisd(0.3 * random.normal(), Eigen::Vector3d(random.normal(), random.normal(), random.normal()).normalized())
            .toRotationMatrix();
    const Eigen::Vector3d t(random.normal(), random.normal(), random.normal());
    const Eigen::Vector3d first(0.3 * random.normal(), 0.3 * random.normal(), 1);
    const Eigen::Vector3d second(0.3 * random.normal(), 0.3 * random.normal(), 1);
    // E(ω, δt) = [t + δt]× exp([ω]×) R and its derivatives at zero.
    const auto essential = [&](const Eigen::Matrix<double, 6, 1>& theta) {
      const Eigen::Vector3d omega = theta.head<3>();
      const Eigen::Matrix3d rotation =
          omega.norm() > 0 ? Eigen::AngleAxisd(omega.norm(), omega.normalized()).toRotationMatrix()
                           : Eigen::Matrix3d::Identity();
      return Eigen::Matrix3d(skew(t + theta.tail<3>()) * rotation * R);
    };
    Eigen::Matrix3d dE[6];
    for (int k = 0; k < 3; ++k) {
      dE[k] = skew(t) * skew(Eigen::Vector3d::Unit(k)) * R;
      dE[3 + k] = skew(Eigen::Vector3d::Unit(k)) * R;
    }
    const auto residual = [&](const Eigen::Matrix<double, 6, 1>& theta) {
      SampsonTerms terms;
      squared_sampson(essential(theta), weights, first, second, &terms);
      return terms.residual / std::sqrt(terms.gradient2);
    };
    const Eigen::Matrix3d E = essential(Eigen::Matrix<double, 6, 1>::Zero());
    SampsonTerms terms;
    ASSERT_TRUE(std::isfinite(squared_sampson(E, weights, first, second, &terms)));
    const Eigen::Matrix<double, 1, 6> J = sampson_residual_jacobian(E, dE, weights, first, second, terms);
    for (int k = 0; k < 6; ++k) {
      const double h = 1e-6;
      Eigen::Matrix<double, 6, 1> step = Eigen::Matrix<double, 6, 1>::Zero();
      step[k] = h;
      const double numeric = (residual(step) - residual(-step)) / (2 * h);
      EXPECT_NEAR(J[k], numeric, 1e-5 * std::max(1.0, std::abs(numeric))) << "trial " << trial << " parameter " << k;
    }
  }
}

}  // namespace
}  // namespace obscura
