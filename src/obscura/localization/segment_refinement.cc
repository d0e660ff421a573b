#include "obscura/localization/segment_refinement.h"

#include "obscura/estimators/semi_generalized_pose.h"
#include "obscura/io/label_map_codec.h"
#include "obscura/localization/segment_matching.h"

namespace obscura {
namespace {

std::vector<Eigen::Vector2d> keypoint_positions(const Features& features) {
  std::vector<Eigen::Vector2d> positions;
  positions.reserve(features.keypoints.size());
  for (const Keypoint& keypoint : features.keypoints) positions.push_back(keypoint.position());
  return positions;
}

}  // namespace

RefinedPose refine_with_segments(const LoadedMap& map, const Camera& query_camera, const cv::Mat& query_labels,
                                 const Features& query, const std::vector<Candidate>& candidates,
                                 const std::vector<InlierMatches>& inlier_matches, const Rigid3d& pose,
                                 const RefinementOptions& options) {
  RefinedPose refined;
  refined.cam_from_world = pose;
  RefinementReport& report = refined.report;
  report.method = options.method;
  if (query_labels.empty()) {
    report.skipped = "the query has no segment labels (a scheme without segments, or an already obfuscated query)";
    return refined;
  }
  const ImageSegments query_segments = describe_segments(query_labels);
  const std::vector<Eigen::Vector2d> query_keypoints = keypoint_positions(query);
  const bool with_features = options.method == PoseRefinement::kSegmentsAndFeatures;
  std::vector<ReferenceView> views;
  std::vector<int> first_centroid;  // per view: index of its first centroid match
  for (size_t c = 0; c < candidates.size(); ++c) {
    const LoadedReference& reference = map.references[candidates[c].reference];
    ReferenceView view;
    view.cam_from_world = reference.cam_from_world;
    view.camera = reference.camera;
    if (with_features) {
      for (const auto& [q, r] : inlier_matches[c]) {
        view.query_points.push_back(q);
        view.reference_points.push_back(r);
      }
    }
    first_centroid.push_back(static_cast<int>(view.query_points.size()));
    if (!reference.labels.empty()) {
      const ImageSegments reference_segments =
          describe_segments(decode_label_map(reference.labels, "map reference " + reference.name));
      std::vector<std::pair<int, int>> matches;
      for (const Match& match : candidates[c].matches) matches.emplace_back(match.query, match.reference);
      for (const CentroidMatch& match :
           match_segment_centroids(query_segments, query_keypoints, reference_segments,
                                   keypoint_positions(reference.features), matches, options.segment_matching)) {
        view.query_points.push_back(match.query_centroid);
        view.reference_points.push_back(match.reference_centroid);
        ++report.centroid_matches;
      }
    }
    views.push_back(std::move(view));
  }
  if (report.centroid_matches == 0) {
    report.skipped = "no segment pairs (the map stores no label maps, or no segments share matches)";
    return refined;
  }
  const PoseEstimate estimate = refine_semi_generalized_pose(query_camera, views, pose, options.max_error_px);
  for (size_t v = 0; v < views.size(); ++v) {
    for (size_t m = first_centroid[v]; m < estimate.inliers[v].size(); ++m) report.centroid_inliers += estimate.inliers[v][m];
  }
  // The refinement leaves the pose as it is with fewer than six matches to work with.
  report.applied = estimate.num_inliers >= 6;
  refined.cam_from_world = estimate.cam_from_world;
  return refined;
}

}  // namespace obscura
