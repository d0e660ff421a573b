#include "obscura/solvers/translation_2pt.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

namespace obscura {
namespace {

TEST(Translation2pt, RecoversTheTranslationOfNoiseFreeCorrespondences) {
  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.3, -1.0, 0.2).normalized()).toRotationMatrix();
  const Eigen::Vector3d t(0.5, -0.2, 3.0);
  const std::array<Eigen::Vector3d, 2> points = {Eigen::Vector3d(1.0, 0.5, 4.0), Eigen::Vector3d(-0.7, 0.2, 6.0)};
  std::array<Eigen::Vector3d, 2> bearings;
  for (int i = 0; i < 2; ++i) bearings[i] = (R * points[i] + t) * (i + 1.5);  // any scale
  Eigen::Vector3d estimate;
  ASSERT_TRUE(translation_2pt(R, bearings, points, &estimate));
  EXPECT_LT((estimate - t).norm(), 1e-10);
}

TEST(Translation2pt, NoisyBearingsGiveANearbyTranslation) {
  const Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  const Eigen::Vector3d t(0.1, 0.0, 1.0);
  const std::array<Eigen::Vector3d, 2> points = {Eigen::Vector3d(-1, 0, 5), Eigen::Vector3d(1, 0.5, 5)};
  std::array<Eigen::Vector3d, 2> bearings;
  for (int i = 0; i < 2; ++i) bearings[i] = (R * points[i] + t).normalized() + Eigen::Vector3d(1e-4, -1e-4, 0);
  Eigen::Vector3d estimate;
  ASSERT_TRUE(translation_2pt(R, bearings, points, &estimate));
  EXPECT_LT((estimate - t).norm(), 0.01);
}

TEST(Translation2pt, ParallelBearingsHaveNoSolution) {
  const std::array<Eigen::Vector3d, 2> bearings = {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 2)};
  const std::array<Eigen::Vector3d, 2> points = {Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 0, 3)};
  Eigen::Vector3d estimate;
  EXPECT_FALSE(translation_2pt(Eigen::Matrix3d::Identity(), bearings, points, &estimate));
}

}  // namespace
}  // namespace obscura
