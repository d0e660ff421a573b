#include "obscura/eval/uncertainty_calibration.h"

#include <gtest/gtest.h>

namespace obscura {
namespace {

nlohmann::json judged(double mahalanobis2) {
  return {{"uncertainty_error", {{"position_mahalanobis2", mahalanobis2}, {"position_error_over_sigma", 1.0}}}};
}

TEST(UncertaintyCalibration, CountsTheTrueCentresInsideThe95PercentEllipsoid) {
  // Five poses with covariances (one far outside its ellipsoid), a query without one and
  // a query not localized.
  const std::vector<nlohmann::json> details = {judged(0.5), judged(2.0), judged(9.475), judged(3.0), judged(40.0),
                                               {{"confidence", 0.3}}, nullptr};
  const nlohmann::json calibration = uncertainty_calibration(details);
  EXPECT_EQ(calibration["poses"], 5);
  EXPECT_DOUBLE_EQ(calibration["median_mahalanobis2"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(calibration["within_95_ellipsoid"].get<double>(), 0.6);
  EXPECT_NEAR(calibration["sigma_scale"].get<double>(), std::sqrt(3.0 / kChiSquare3Median), 1e-12);
  ASSERT_TRUE(uncertainty_table(calibration));
  EXPECT_EQ(uncertainty_table(calibration)->rows[1][1], "60 %");

  EXPECT_TRUE(uncertainty_calibration({{{"confidence", 0.3}}}).is_null());
  EXPECT_FALSE(uncertainty_table(nullptr));
}

TEST(UncertaintyCalibration, JudgesTheEstimatedCentreUnderItsCovariance) {
  PoseUncertainty uncertainty;
  uncertainty.covariance.bottomRightCorner<3, 3>() = Eigen::Vector3d(0.01 * 0.01, 0.02 * 0.02, 0.04 * 0.04).asDiagonal();
  uncertainty.covariance.topLeftCorner<3, 3>() = 1e-6 * Eigen::Matrix3d::Identity();
  const Rigid3d truth;
  // 3 cm along y is 1.5 σ there; along x it would be 3 σ.
  const Rigid3d along_y = Rigid3d::from_center(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0.03, 0));
  const nlohmann::json json = uncertainty_error_json(uncertainty, along_y, truth);
  EXPECT_NEAR(json["position_mahalanobis2"].get<double>(), 2.25, 1e-9);
  EXPECT_NEAR(json["position_error_over_sigma"].get<double>(), 0.75, 1e-9);  // σ is 4 cm along z
  const Rigid3d along_x = Rigid3d::from_center(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.03, 0, 0));
  EXPECT_NEAR(uncertainty_error_json(uncertainty, along_x, truth)["position_mahalanobis2"].get<double>(), 9.0, 1e-9);
}

}  // namespace
}  // namespace obscura
