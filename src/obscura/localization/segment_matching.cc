#include "obscura/localization/segment_matching.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "obscura/util/error.h"

namespace obscura {

void SegmentMatchingOptions::check() const {
  if (dilation_px < 0) fail("segment matching dilation_px: expected >= 0, got {}", dilation_px);
  if (min_segment_area_px < 1) fail("segment matching min_segment_area_px: expected >= 1, got {}", min_segment_area_px);
  if (min_pair_matches < 1) fail("segment matching min_pair_matches: expected >= 1, got {}", min_pair_matches);
  if (!(min_pair_iou >= 0 && min_pair_iou <= 1)) {
    fail("segment matching min_pair_iou: expected a value in [0, 1], got {}", min_pair_iou);
  }
}

ImageSegments describe_segments(const cv::Mat& labels) {
  if (labels.empty() || labels.type() != CV_32SC1) fail("segment labels: expected a non-empty CV_32S label map");
  ImageSegments segments;
  segments.labels = labels;
  std::vector<double> sum_x, sum_y;
  for (int y = 0; y < labels.rows; ++y) {
    const int32_t* row = labels.ptr<int32_t>(y);
    for (int x = 0; x < labels.cols; ++x) {
      const int32_t label = row[x];
      if (label < 0) fail("segment labels: negative label {} at pixel ({}, {})", label, x, y);
      if (static_cast<size_t>(label) >= segments.areas.size()) {
        segments.areas.resize(label + 1, 0);
        segments.touches_frame.resize(label + 1, 0);
        sum_x.resize(label + 1, 0);
        sum_y.resize(label + 1, 0);
      }
      ++segments.areas[label];
      if (x == 0 || y == 0 || x == labels.cols - 1 || y == labels.rows - 1) segments.touches_frame[label] = 1;
      sum_x[label] += x + 0.5;
      sum_y[label] += y + 0.5;
    }
  }
  segments.centroids.resize(segments.areas.size(), Eigen::Vector2d::Zero());
  for (size_t s = 0; s < segments.areas.size(); ++s) {
    if (segments.areas[s] > 0) segments.centroids[s] = Eigen::Vector2d(sum_x[s], sum_y[s]) / segments.areas[s];
  }
  return segments;
}

std::vector<std::vector<int>> assign_to_segments(const ImageSegments& segments,
                                                 const std::vector<Eigen::Vector2d>& points,
                                                 const SegmentMatchingOptions& options) {
  options.check();
  const int r = options.dilation_px;
  std::vector<cv::Point> disk;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      if (dx * dx + dy * dy <= r * r) disk.emplace_back(dx, dy);
    }
  }
  const cv::Mat& labels = segments.labels;
  std::vector<std::vector<int>> assigned(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) continue;
    const int px = static_cast<int>(std::floor(points[i].x())), py = static_cast<int>(std::floor(points[i].y()));
    if (px < 0 || py < 0 || px >= labels.cols || py >= labels.rows) continue;
    std::vector<int>& found = assigned[i];
    for (const cv::Point& offset : disk) {
      const int x = px + offset.x, y = py + offset.y;
      if (x < 0 || y < 0 || x >= labels.cols || y >= labels.rows) continue;
      const int label = labels.at<int32_t>(y, x);
      if (segments.areas[label] < options.min_segment_area_px) continue;
      if (options.drop_frame_segments && segments.touches_frame[label]) continue;
      if (std::find(found.begin(), found.end(), label) == found.end()) found.push_back(label);
    }
    std::sort(found.begin(), found.end());
  }
  return assigned;
}

std::vector<CentroidMatch> match_segment_centroids(const ImageSegments& query,
                                                   const std::vector<Eigen::Vector2d>& query_keypoints,
                                                   const ImageSegments& reference,
                                                   const std::vector<Eigen::Vector2d>& reference_keypoints,
                                                   const std::vector<std::pair<int, int>>& matches,
                                                   const SegmentMatchingOptions& options) {
  options.check();
  const std::vector<std::vector<int>> query_segments = assign_to_segments(query, query_keypoints, options);
  const std::vector<std::vector<int>> reference_segments = assign_to_segments(reference, reference_keypoints, options);
  std::vector<int> query_features(query.areas.size(), 0), reference_features(reference.areas.size(), 0);
  for (const std::vector<int>& in : query_segments) {
    for (const int s : in) ++query_features[s];
  }
  for (const std::vector<int>& in : reference_segments) {
    for (const int s : in) ++reference_features[s];
  }
  std::map<std::pair<int, int>, int> pair_matches;
  for (const auto& [q, r] : matches) {
    if (q < 0 || r < 0 || q >= static_cast<int>(query_keypoints.size()) ||
        r >= static_cast<int>(reference_keypoints.size())) {
      fail("segment matching: match ({}, {}) indexes past {} query / {} reference keypoints", q, r,
           query_keypoints.size(), reference_keypoints.size());
    }
    for (const int sq : query_segments[q]) {
      for (const int sr : reference_segments[r]) ++pair_matches[{sq, sr}];
    }
  }
  std::vector<CentroidMatch> candidates;
  for (const auto& [segments, count] : pair_matches) {
    if (count < options.min_pair_matches) continue;
    CentroidMatch match;
    match.query_segment = segments.first;
    match.reference_segment = segments.second;
    match.matches = count;
    match.iou = static_cast<double>(count) /
                (query_features[segments.first] + reference_features[segments.second] - count);
    if (match.iou < options.min_pair_iou) continue;
    match.query_centroid = query.centroids[segments.first];
    match.reference_centroid = reference.centroids[segments.second];
    candidates.push_back(match);
  }
  // Best IoU first; ties by more matches, then by segment ids, so the result is deterministic.
  std::sort(candidates.begin(), candidates.end(), [](const CentroidMatch& a, const CentroidMatch& b) {
    if (a.iou != b.iou) return a.iou > b.iou;
    if (a.matches != b.matches) return a.matches > b.matches;
    if (a.query_segment != b.query_segment) return a.query_segment < b.query_segment;
    return a.reference_segment < b.reference_segment;
  });
  std::vector<char> query_used(query.areas.size(), 0), reference_used(reference.areas.size(), 0);
  std::vector<CentroidMatch> paired;
  for (const CentroidMatch& candidate : candidates) {
    if (query_used[candidate.query_segment] || reference_used[candidate.reference_segment]) continue;
    query_used[candidate.query_segment] = reference_used[candidate.reference_segment] = 1;
    paired.push_back(candidate);
  }
  return paired;
}

}  // namespace obscura
