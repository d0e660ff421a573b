#include "obscura/localization/pose_confidence.h"

#include <algorithm>
#include <cmath>

namespace obscura {
namespace {

double effective_references(const std::vector<InlierMatches>& inliers_per_reference) {
  double sum = 0, sum_of_squares = 0;
  for (const InlierMatches& inliers : inliers_per_reference) {
    const double n = static_cast<double>(inliers.size());
    sum += n;
    sum_of_squares += n * n;
  }
  return sum_of_squares > 0 ? sum * sum / sum_of_squares : 0.0;
}

}  // namespace

double pose_confidence(const PoseHypothesis& pose, const TrackCheckOptions& check) {
  if (!pose.localized || pose.num_tracks_checked <= 0) return 0.0;
  const double agreement = static_cast<double>(pose.num_tracks_agreeing) / pose.num_tracks_checked;
  const int supporting = pose.num_tracks_placing.value_or(pose.num_tracks_agreeing);
  const double support = 1.0 - std::exp(-supporting / (2.0 * std::max(1, check.min_tracks)));
  const double spread = std::clamp(effective_references(pose.inlier_matches) - 1.0, 0.0, 1.0);
  return std::clamp(agreement, 0.0, 1.0) * support * spread;
}

}  // namespace obscura
