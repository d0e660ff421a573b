#include "obscura/localization/segment_matching.h"

#include <gtest/gtest.h>

#include "obscura/util/error.h"

namespace obscura {
namespace {

// Background 0, two rectangles 1 and 2, and a 5x5 speck 3 (under the 100 px minimum).
cv::Mat scene_labels(int dx, int dy) {
  cv::Mat labels(90, 130, CV_32S, cv::Scalar(0));
  labels(cv::Rect(20 + dx, 20 + dy, 30, 30)).setTo(1);
  labels(cv::Rect(70 + dx, 25 + dy, 30, 35)).setTo(2);
  labels(cv::Rect(5 + dx, 70 + dy, 5, 5)).setTo(3);
  return labels;
}

// Keypoints on the rectangles' borders and corners, as border images give them.
std::vector<Eigen::Vector2d> border_points(int dx, int dy) {
  std::vector<Eigen::Vector2d> points;
  for (int k = 0; k < 6; ++k) {
    points.emplace_back(20 + dx + 5 * k + 0.5, 20 + dy + 0.5);   // top edge of 1
    points.emplace_back(70 + dx + 0.5, 25 + dy + 6 * k + 0.5);   // left edge of 2
  }
  points.emplace_back(7 + dx, 72 + dy);  // on the speck: only the background counts
  return points;
}

std::vector<std::pair<int, int>> identity_matches(size_t n) {
  std::vector<std::pair<int, int>> matches;
  for (size_t i = 0; i < n; ++i) matches.emplace_back(static_cast<int>(i), static_cast<int>(i));
  return matches;
}

TEST(SegmentMatching, CentroidIsTheMeanPixelCentre) {
  const ImageSegments segments = describe_segments(scene_labels(0, 0));
  ASSERT_EQ(segments.areas.size(), 4u);
  EXPECT_EQ(segments.areas[1], 900);
  EXPECT_EQ(segments.areas[3], 25);
  // Columns 20..49 have centres 20.5..49.5.
  EXPECT_DOUBLE_EQ(segments.centroids[1].x(), 35.0);
  EXPECT_DOUBLE_EQ(segments.centroids[1].y(), 35.0);
  EXPECT_DOUBLE_EQ(segments.centroids[2].x(), 85.0);
  EXPECT_DOUBLE_EQ(segments.centroids[2].y(), 42.5);
}

TEST(SegmentMatching, KeypointsJoinEverySegmentTheirDilatedMasksCover) {
  const ImageSegments segments = describe_segments(scene_labels(0, 0));
  EXPECT_EQ(segments.touches_frame, (std::vector<char>{1, 0, 0, 0}));
  SegmentMatchingOptions options;
  options.drop_frame_segments = false;
  const auto assigned = assign_to_segments(
      segments, {{20.5, 20.5}, {35, 35}, {35, 15.5}, {35, 14.5}, {7, 72}, {-3, 5}, {500, 5}}, options);
  EXPECT_EQ(assigned[0], (std::vector<int>{0, 1}));  // on the border
  EXPECT_EQ(assigned[1], (std::vector<int>{1}));     // deep inside
  EXPECT_EQ(assigned[2], (std::vector<int>{0, 1}));  // pixel row 15: 5 px above the rectangle's first row
  EXPECT_EQ(assigned[3], (std::vector<int>{0}));     // row 14: 6 px above
  EXPECT_EQ(assigned[4], (std::vector<int>{0}));     // the speck is too small to count
  EXPECT_TRUE(assigned[5].empty());                  // outside the image
  EXPECT_TRUE(assigned[6].empty());

  SegmentMatchingOptions tight = options;
  tight.dilation_px = 0;
  EXPECT_EQ(assign_to_segments(segments, {{20.5, 20.5}, {20.5, 19.5}}, tight),
            (std::vector<std::vector<int>>{{1}, {0}}));
  // By default the background, cut by the image frame, counts for nothing.
  EXPECT_EQ(assign_to_segments(segments, {{20.5, 20.5}, {7, 72}}, {}), (std::vector<std::vector<int>>{{1}, {}}));
}

TEST(SegmentMatching, PairsCorrespondingSegmentsAndMatchesTheirCentroids) {
  const ImageSegments query = describe_segments(scene_labels(0, 0));
  const ImageSegments reference = describe_segments(scene_labels(6, 4));
  const auto query_points = border_points(0, 0);
  const auto reference_points = border_points(6, 4);
  SegmentMatchingOptions with_frame;
  with_frame.drop_frame_segments = false;
  const auto matches = match_segment_centroids(query, query_points, reference, reference_points,
                                               identity_matches(query_points.size()), with_frame);
  // Segments 1 and 2 pair with themselves and move with the view; the background pairs too.
  ASSERT_EQ(matches.size(), 3u);
  std::vector<int> seen;
  for (const CentroidMatch& match : matches) {
    EXPECT_EQ(match.query_segment, match.reference_segment);
    seen.push_back(match.query_segment);
    EXPECT_GT(match.iou, 0);
    EXPECT_LE(match.iou, 1);
    if (match.query_segment == 0) continue;
    EXPECT_NEAR((match.reference_centroid - match.query_centroid - Eigen::Vector2d(6, 4)).norm(), 0, 1e-9);
    EXPECT_EQ(match.matches, 6);
    // Every feature of the segment is matched: IoU 1.
    EXPECT_DOUBLE_EQ(match.iou, 1.0);
  }
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2}));
  // By default the background (cut by the frame) does not pair.
  EXPECT_EQ(match_segment_centroids(query, query_points, reference, reference_points,
                                    identity_matches(query_points.size()), {})
                .size(),
            2u);
}

TEST(SegmentMatching, EachSegmentPairsOnceAndWeakPairsAreDropped) {
  const ImageSegments query = describe_segments(scene_labels(0, 0));
  const ImageSegments reference = describe_segments(scene_labels(0, 0));
  const auto points = border_points(0, 0);
  // Matches of rectangle 1's keypoints cross over to rectangle 2's: 1 pairs with 2 and,
  // one to one, 2 can then pair with 1 only.
  std::vector<std::pair<int, int>> crossed;
  for (int k = 0; k < 6; ++k) crossed.emplace_back(2 * k, 2 * k + 1);
  SegmentMatchingOptions options;
  options.min_pair_iou = 0;
  options.drop_frame_segments = false;
  const auto matches = match_segment_centroids(query, points, reference, points, crossed, options);
  std::vector<int> query_used, reference_used;
  for (const CentroidMatch& match : matches) {
    query_used.push_back(match.query_segment);
    reference_used.push_back(match.reference_segment);
  }
  std::sort(query_used.begin(), query_used.end());
  std::sort(reference_used.begin(), reference_used.end());
  EXPECT_EQ(std::unique(query_used.begin(), query_used.end()), query_used.end());
  EXPECT_EQ(std::unique(reference_used.begin(), reference_used.end()), reference_used.end());
  bool one_to_two = false;
  for (const CentroidMatch& match : matches) one_to_two = one_to_two || (match.query_segment == 1 && match.reference_segment == 2);
  EXPECT_TRUE(one_to_two);

  options.min_pair_matches = 7;  // more than any pair has
  EXPECT_TRUE(match_segment_centroids(query, points, reference, points, crossed, options).empty());
}

TEST(SegmentMatching, BadInputIsRefused) {
  const ImageSegments segments = describe_segments(scene_labels(0, 0));
  EXPECT_THROW(describe_segments(cv::Mat(4, 4, CV_8U, cv::Scalar(0))), Error);
  EXPECT_THROW(describe_segments(cv::Mat(4, 4, CV_32S, cv::Scalar(-1))), Error);
  EXPECT_THROW(match_segment_centroids(segments, {{1, 1}}, segments, {{1, 1}}, {{0, 1}}, {}), Error);
  SegmentMatchingOptions options;
  options.min_pair_iou = 1.5;
  EXPECT_THROW(options.check(), Error);
  options = {};
  options.dilation_px = -1;
  EXPECT_THROW(options.check(), Error);
}

}  // namespace
}  // namespace obscura
