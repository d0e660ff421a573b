#pragma once

#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

namespace obscura {

// Segment-centroid matches (the paper's supplementary "Pose refinement based on
// segmentation masks"): segment borders are rarely pixel-exact, but a segment that comes
// out slightly larger or smaller in another view keeps nearly the same centroid, so one
// match between the centroids of two corresponding segments can be more stable than the
// keypoint matches along their borders.
struct SegmentMatchingOptions {
  // A keypoint belongs to every segment whose mask, dilated by this radius, covers it:
  // keypoints of border images lie on the border between two segments.
  int dilation_px = 5;
  int min_segment_area_px = 100;  // smaller segments are dropped
  // Segments cut by the image frame are dropped too: their centroid moves with the
  // frame, not with the scene.
  bool drop_frame_segments = true;
  // A segment pair needs this many keypoint matches and this IoU of its matches
  // (matches / features of both segments) to be paired.
  int min_pair_matches = 3;
  double min_pair_iou = 0.05;
  void check() const;
};

// The segments of one image: CV_32S labels 0..n-1 (segment_count), each segment's area
// and centroid (the mean pixel coordinate, in COLMAP's pixel convention: the top-left
// pixel's centre is (0.5, 0.5), as for keypoints).
struct ImageSegments {
  cv::Mat labels;
  std::vector<int> areas;
  std::vector<Eigen::Vector2d> centroids;
  std::vector<char> touches_frame;  // has a pixel in the first or last row or column
};
ImageSegments describe_segments(const cv::Mat& labels);

// For each point (COLMAP pixel convention), the kept segments within dilation_px of it,
// ascending. Points outside the image belong to none.
std::vector<std::vector<int>> assign_to_segments(const ImageSegments& segments,
                                                 const std::vector<Eigen::Vector2d>& points,
                                                 const SegmentMatchingOptions& options);

struct CentroidMatch {
  int query_segment = 0, reference_segment = 0;
  Eigen::Vector2d query_centroid, reference_centroid;
  int matches = 0;   // keypoint matches between the two segments
  double iou = 0;    // matches / (features in the query segment + in the reference segment - matches)
};

// Pairs the segments of a query and a reference by the IoU of their keypoint matches,
// greedily best first and one to one, and returns one centroid match per pair.
// `matches` index `query_keypoints` and `reference_keypoints`.
std::vector<CentroidMatch> match_segment_centroids(const ImageSegments& query,
                                                   const std::vector<Eigen::Vector2d>& query_keypoints,
                                                   const ImageSegments& reference,
                                                   const std::vector<Eigen::Vector2d>& reference_keypoints,
                                                   const std::vector<std::pair<int, int>>& matches,
                                                   const SegmentMatchingOptions& options);

}  // namespace obscura
