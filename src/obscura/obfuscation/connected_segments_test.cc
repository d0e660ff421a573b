#include "obscura/obfuscation/connected_segments.h"

#include <gtest/gtest.h>

#include "obscura/obfuscation/label_rendering.h"

namespace obscura {
namespace {

cv::Mat from_rows(const std::vector<std::vector<int>>& rows) {
  cv::Mat m(static_cast<int>(rows.size()), static_cast<int>(rows[0].size()), CV_32S);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x) m.at<int>(y, x) = rows[y][x];
  return m;
}

TEST(LabelMap, RelabelSplitsDisconnectedRegionsInRasterOrder) {
  const cv::Mat labels = from_rows({{5, 5, 9, 5},
                                    {9, 9, 9, 5},
                                    {5, 9, 7, 7}});
  int count = 0;
  const cv::Mat relabelled = relabel_connected(labels, &count);
  // Regions: the top-left 5s (0), the 9s (1), the right 5s (2), the lone 5 (3), the 7s (4).
  EXPECT_EQ(count, 5);
  const cv::Mat expected = from_rows({{0, 0, 1, 2}, {1, 1, 1, 2}, {3, 1, 4, 4}});
  EXPECT_EQ(cv::norm(relabelled, expected, cv::NORM_INF), 0);
  EXPECT_EQ(segment_count(relabelled), 5);
  // 8 and 16-bit maps give the same result.
  cv::Mat as16;
  labels.convertTo(as16, CV_16U);
  EXPECT_EQ(cv::norm(relabel_connected(as16), expected, cv::NORM_INF), 0);
  // A U-shape that joins late is one region.
  const cv::Mat u = from_rows({{1, 0, 1}, {1, 0, 1}, {1, 1, 1}});
  EXPECT_EQ(cv::norm(relabel_connected(u), from_rows({{0, 1, 0}, {0, 1, 0}, {0, 0, 0}}), cv::NORM_INF), 0);
}

TEST(LabelRender, BordersFollowBoundariesWithTheRequestedThickness) {
  cv::Mat labels(6, 8, CV_32S, cv::Scalar(0));
  labels(cv::Rect(4, 0, 4, 6)).setTo(1);
  const cv::Mat one = render_borders(labels, 1);
  const cv::Mat two = render_borders(labels, 2);
  for (int y = 0; y < 6; ++y) {
    for (int x = 0; x < 8; ++x) {
      EXPECT_EQ(one.at<uint8_t>(y, x), x == 3 ? 0 : 255);
      EXPECT_EQ(two.at<uint8_t>(y, x), (x == 3 || x == 4) ? 0 : 255);
    }
  }
  EXPECT_EQ(cv::countNonZero(render_borders(labels, 4) == 0), 4 * 6);
  EXPECT_EQ(default_border_thickness(cv::Size(1024, 768)), 1);
  EXPECT_EQ(default_border_thickness(cv::Size(1600, 1200)), 2);
}

TEST(LabelRender, RandomColoursDependOnTheSeedOnly) {
  cv::Mat labels(4, 4, CV_32S);
  for (int i = 0; i < 16; ++i) labels.at<int>(i / 4, i % 4) = i;
  const cv::Mat a = render_random_colours(labels, 1);
  EXPECT_EQ(cv::norm(a, render_random_colours(labels, 1), cv::NORM_INF), 0);
  EXPECT_GT(cv::norm(a, render_random_colours(labels, 2), cv::NORM_INF), 0);
  // Fixed class colours: the same everywhere.
  EXPECT_EQ(cv::norm(render_label_colours(labels), render_label_colours(labels), cv::NORM_INF), 0);
}

}  // namespace
}  // namespace obscura
