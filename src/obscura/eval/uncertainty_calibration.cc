#include "obscura/eval/uncertainty_calibration.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "obscura/eval/accuracy.h"

namespace obscura {

nlohmann::json uncertainty_error_json(const PoseUncertainty& uncertainty, const Rigid3d& estimate,
                                      const Rigid3d& truth) {
  const Eigen::Vector3d offset = estimate.center() - truth.center();
  return {{"position_mahalanobis2", uncertainty.squared_position_mahalanobis(offset)},
          {"position_error_over_sigma", offset.norm() / uncertainty.position_sigma()}};
}

nlohmann::json uncertainty_calibration(const std::vector<nlohmann::json>& details) {
  std::vector<double> mahalanobis2;
  for (const nlohmann::json& query : details) {
    if (!query.is_object() || !query.contains("uncertainty_error")) continue;
    mahalanobis2.push_back(query["uncertainty_error"]["position_mahalanobis2"].get<double>());
  }
  if (mahalanobis2.empty()) return nullptr;
  std::sort(mahalanobis2.begin(), mahalanobis2.end());
  const size_t n = mahalanobis2.size();
  const double median = median_with_failures(mahalanobis2);
  const auto inside = std::upper_bound(mahalanobis2.begin(), mahalanobis2.end(), kChiSquare3Quantile95);
  return {{"poses", n},
          {"median_mahalanobis2", median},
          {"calibrated_median_mahalanobis2", kChiSquare3Median},
          {"within_95_ellipsoid", static_cast<double>(inside - mahalanobis2.begin()) / n},
          {"sigma_scale", std::sqrt(median / kChiSquare3Median)}};
}

std::optional<ReportTable> uncertainty_table(const nlohmann::json& calibration) {
  if (!calibration.is_object()) return std::nullopt;
  ReportTable table;
  table.title = "Pose uncertainty: how the true camera centres lie in the poses' covariances";
  table.header = {"", "measured", "calibrated"};
  table.rows = {{"localized poses with a covariance", fmt::format("{}", calibration["poses"].get<int>()), ""},
                {"true centres inside the 95 % ellipsoid",
                 fmt::format("{:.0f} %", 100 * calibration["within_95_ellipsoid"].get<double>()), "95 %"},
                {"median squared Mahalanobis distance",
                 fmt::format("{:.2f}", calibration["median_mahalanobis2"].get<double>()),
                 fmt::format("{:.2f}", kChiSquare3Median)},
                {"σ would need scaling by", fmt::format("{:.2f}", calibration["sigma_scale"].get<double>()), "1"}};
  return table;
}

}  // namespace obscura
