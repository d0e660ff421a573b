#pragma once

#include <optional>
#include <vector>

#include <nlohmann/json.hpp>

#include "obscura/eval/report.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/pose_uncertainty.h"

namespace obscura {

// Whether the poses' covariances (localization/pose_uncertainty.h) describe their errors.
// For a localized query with one, d² is the squared Mahalanobis distance of the true
// centre from the estimated one under the centre's covariance. Calibrated covariances give
// d² a χ² distribution with 3 degrees of freedom: a median of 2.366, and 95 % of the true
// centres inside the 95 % ellipsoid, d² ≤ 7.815.
constexpr double kChiSquare3Median = 2.366;
constexpr double kChiSquare3Quantile95 = 7.815;

// What eval writes into a query's details: {"position_mahalanobis2": d²,
// "position_error_over_sigma": the centre's error over position_sigma()}.
nlohmann::json uncertainty_error_json(const PoseUncertainty& uncertainty, const Rigid3d& estimate,
                                      const Rigid3d& truth);

// Over the queries' details that hold "uncertainty_error": {"poses", "median_mahalanobis2",
// "calibrated_median_mahalanobis2" (2.366), "within_95_ellipsoid" (the share of true centres
// inside it; 0.95 when calibrated), "sigma_scale" (√(median / 2.366): what the σ would have
// to be multiplied by for the median to match)}. Null when no query has one.
nlohmann::json uncertainty_calibration(const std::vector<nlohmann::json>& details);

// The calibration as a report table.
std::optional<ReportTable> uncertainty_table(const nlohmann::json& calibration);

}  // namespace obscura
