#include "obscura/obfuscation/segmenter.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/obfuscation/connected_segments.h"
#include "obscura/obfuscation/label_rendering.h"
#include "obscura/testing/testing.h"

namespace obscura {
namespace {

constexpr int kWidth = 1536;
constexpr int kHeight = 1024;

// A slanted straight edge between two colours at a known sub-pixel position, rendered at
// 8x and area-averaged (so it is anti-aliased like a photo), with a little noise.
double edge_x(double y) { return 700.3 + 0.137 * y; }

cv::Mat slanted_edge_image() {
  constexpr int kSuper = 8;
  cv::Mat big(kHeight * kSuper, kWidth * kSuper, CV_8UC3, cv::Scalar(60, 90, 150));
  for (int y = 0; y < big.rows; ++y) {
    const double x0 = edge_x((y + 0.5) / kSuper) * kSuper;
    big.row(y).colRange(static_cast<int>(std::ceil(x0 - 0.5)), big.cols).setTo(cv::Scalar(170, 160, 90));
  }
  cv::Mat image;
  cv::resize(big, image, cv::Size(kWidth, kHeight), 0, 0, cv::INTER_AREA);
  cv::Mat noise(image.size(), CV_16SC3);
  cv::RNG rng(5);
  rng.fill(noise, cv::RNG::NORMAL, 0, 2);
  image.convertTo(image, CV_16SC3);
  image += noise;
  image.convertTo(image, CV_8UC3);
  return image;
}

// Mean distance, over rows away from the image's top and bottom, between the true edge
// and the column boundary where the labels change (pixel x covers [x, x + 1)).
double mean_border_error(const cv::Mat& labels) {
  double sum = 0;
  int rows = 0;
  for (int y = 50; y < labels.rows - 50; ++y) {
    const double truth = edge_x(y + 0.5);
    const int* l = labels.ptr<int>(y);
    double nearest = 1e9;
    for (int x = 1; x < labels.cols; ++x) {
      if (l[x] != l[x - 1] && std::abs(x - truth) < std::abs(nearest - truth)) nearest = x;
    }
    sum += std::abs(nearest - truth);
    ++rows;
  }
  return sum / rows;
}

std::set<int> labels_in(const cv::Mat& labels) {
  std::set<int> seen;
  for (int y = 0; y < labels.rows; ++y)
    for (int x = 0; x < labels.cols; ++x) seen.insert(labels.at<int>(y, x));
  return seen;
}

// Share of the black pixels of `borders` within `max_px` of a black pixel of `other`.
double share_of_borders_near(const cv::Mat& borders, const cv::Mat& other, float max_px) {
  cv::Mat other_distance;
  cv::distanceTransform(other, other_distance, cv::DIST_L2, 3);
  int total = 0, near = 0;
  for (int y = 0; y < borders.rows; ++y)
    for (int x = 0; x < borders.cols; ++x)
      if (borders.at<uint8_t>(y, x) == 0) {
        ++total;
        near += other_distance.at<float>(y, x) <= max_px;
      }
  return near / static_cast<double>(total);
}

SegmenterOptions with_input_borders(bool on) {
  SegmenterOptions options = SegmenterOptions::preset(Granularity::fine);
  options.input_resolution_borders = on;
  return options;
}

TEST(Segmenter, GranularityAndScaleInvariance) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat image = read_image(testing::shared_data_dir() / "strecha/fountain-P11/images/0003.jpg");
  const cv::Mat fine = segment_image(image, SegmenterOptions::preset(Granularity::fine));
  const cv::Mat coarse = segment_image(image, SegmenterOptions::preset(Granularity::coarse));
  EXPECT_GT(segment_count(fine), 2 * segment_count(coarse));
  EXPECT_GT(segment_count(coarse), 5);
  // Segments are connected and small ones were absorbed.
  int count = 0;
  EXPECT_EQ(cv::norm(relabel_connected(fine, &count), fine, cv::NORM_INF), 0);
  std::vector<int> area(count, 0);
  for (int y = 0; y < fine.rows; ++y)
    for (int x = 0; x < fine.cols; ++x) ++area[fine.at<int>(y, x)];
  EXPECT_GT(*std::min_element(area.begin(), area.end()), 0);

  // The same scene at 60% of the size segments alike: borders agree within 3 px.
  cv::Mat small;
  cv::resize(image, small, cv::Size(), 0.6, 0.6, cv::INTER_AREA);
  cv::Mat small_labels = segment_image(small, SegmenterOptions::preset(Granularity::fine));
  cv::resize(small_labels, small_labels, image.size(), 0, 0, cv::INTER_NEAREST_EXACT);
  const cv::Mat borders_full = render_borders(fine, 1), borders_small = render_borders(small_labels, 1);
  EXPECT_GT(share_of_borders_near(borders_full, borders_small, 3.0f), 0.75);
  EXPECT_GT(share_of_borders_near(borders_small, borders_full, 3.0f), 0.75);
}

TEST(Segmenter, BordersSitOnTheInputImagesEdgeRatherThanOnTheWorkingGrid) {
  const cv::Mat image = slanted_edge_image();
  const cv::Mat on_grid = segment_image(image, with_input_borders(false));
  const cv::Mat placed = segment_image(image, with_input_borders(true));
  ASSERT_EQ(labels_in(on_grid).size(), 2u);
  ASSERT_EQ(labels_in(placed).size(), 2u);
  // The working grid is 2 input pixels here: its borders step along the slant.
  const double grid_error = mean_border_error(on_grid);
  const double placed_error = mean_border_error(placed);
  EXPECT_GT(grid_error, 0.5);
  EXPECT_LT(placed_error, 0.4);
  EXPECT_LT(placed_error, 0.5 * grid_error);
}

TEST(Segmenter, ASegmentNarrowerThanTheReleasedBandIsKept) {
  // A dark stripe 5 input pixels wide (2.5 working pixels): only its innermost pixels
  // are further than the released band from its borders.
  cv::Mat image(kHeight, kWidth, CV_8UC3, cv::Scalar(200, 200, 200));
  image(cv::Rect(300, 200, 5, 600)).setTo(cv::Scalar(20, 20, 20));
  const cv::Mat on_grid = segment_image(image, with_input_borders(false));
  const cv::Mat placed = segment_image(image, with_input_borders(true));
  ASSERT_NE(on_grid.at<int>(500, 302), on_grid.at<int>(500, 290));
  // (A neck of the band's width may part a segment in two; none disappears.)
  EXPECT_GE(labels_in(placed).size(), labels_in(on_grid).size());
  EXPECT_LE(labels_in(placed).size(), labels_in(on_grid).size() + 1);
  EXPECT_NE(placed.at<int>(500, 302), placed.at<int>(500, 290));
  EXPECT_EQ(placed.at<int>(500, 290), placed.at<int>(500, 320));
}

TEST(Segmenter, PlacingBordersMovesThemOnlyWithinTheWorkingGridsStep) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat image = read_image(testing::shared_data_dir() / "strecha/fountain-P11/images/0003.jpg");
  const cv::Mat on_grid = segment_image(image, with_input_borders(false));
  const cv::Mat placed = segment_image(image, with_input_borders(true));
  // The same segmentation: about as many segments, and borders within the released band
  // (1 px) plus two of the grid's borders.
  const double grid_count = labels_in(on_grid).size();
  const double placed_count = labels_in(placed).size();
  EXPECT_NEAR(placed_count / grid_count, 1.0, 0.05);
  EXPECT_GT(share_of_borders_near(render_borders(placed, 1), render_borders(on_grid, 1), 3.0f), 0.97);
  // And the borders changed: a refinement that did nothing would also pass the above.
  cv::Mat differ;
  cv::compare(on_grid, placed, differ, cv::CMP_NE);
  EXPECT_GT(cv::countNonZero(differ), 1000);
}

}  // namespace
}  // namespace obscura
