#include "obscura/features/binary_rendering.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "obscura/features/extractor.h"
#include "obscura/features/matcher.h"
#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

// White 200×100 image with a one-pixel black vertical line at column 50.
cv::Mat line_drawing() {
  cv::Mat image(100, 200, CV_8UC1, cv::Scalar(255));
  image.col(50).setTo(0);
  return image;
}

BinaryRenderingOptions distance_options(double range) {
  BinaryRenderingOptions options;
  options.mode = BinaryRendering::kDistance;
  options.range = range;
  return options;
}

TEST(BinaryRendering, DistanceRisesLinearlyAndSaturates) {
  // range 0.05 of the 200 px side: saturation at 10 px.
  const cv::Mat rendered = render_for_extraction(line_drawing(), distance_options(0.05));
  ASSERT_EQ(rendered.type(), CV_8UC1);
  EXPECT_EQ(rendered.at<uchar>(40, 50), 0);
  EXPECT_NEAR(rendered.at<uchar>(40, 55), 127.5, 1.0);
  EXPECT_NEAR(rendered.at<uchar>(40, 45), 127.5, 1.0);
  EXPECT_EQ(rendered.at<uchar>(40, 70), 255);
  EXPECT_EQ(rendered.at<uchar>(40, 10), 255);
}

TEST(BinaryRendering, InkIsTheMinorityWhicheverColourItHas) {
  const cv::Mat drawing = line_drawing();
  const cv::Mat inverted = 255 - drawing;
  const cv::Mat a = render_for_extraction(drawing, distance_options(0.05));
  const cv::Mat b = render_for_extraction(inverted, distance_options(0.05));
  EXPECT_EQ(cv::norm(a, b, cv::NORM_INF), 0.0);
}

TEST(BinaryRendering, AutoRendersOnlyTwoValuedImages) {
  BinaryRenderingOptions options = distance_options(0.05);
  options.mode = BinaryRendering::kAuto;
  cv::Mat photo(100, 200, CV_8UC1);
  for (int r = 0; r < photo.rows; ++r) photo.row(r).setTo(r);  // grey ramp
  EXPECT_EQ(cv::norm(render_for_extraction(photo, options), photo, cv::NORM_INF), 0.0);
  const cv::Mat drawing = line_drawing();
  EXPECT_GT(cv::norm(render_for_extraction(drawing, options), drawing, cv::NORM_INF), 0.0);
  options.mode = BinaryRendering::kNone;
  EXPECT_EQ(cv::norm(render_for_extraction(drawing, options), drawing, cv::NORM_INF), 0.0);
}

TEST(BinaryRendering, BoundariesOfLabelMasksRenderLikeBorders) {
  // Two grey regions meeting at column 50: the boundary pixels (column 49, whose right
  // neighbour differs) are the ink.
  cv::Mat mask(100, 200, CV_8UC1, cv::Scalar(90));
  mask.colRange(50, 200).setTo(170);
  BinaryRenderingOptions options = distance_options(0.05);
  options.mode = BinaryRendering::kBoundaries;
  const cv::Mat rendered = render_for_extraction(mask, options);
  EXPECT_EQ(rendered.at<uchar>(40, 49), 0);
  EXPECT_NEAR(rendered.at<uchar>(40, 54), 127.5, 1.0);
  EXPECT_NEAR(rendered.at<uchar>(40, 44), 127.5, 1.0);
  EXPECT_EQ(rendered.at<uchar>(40, 100), 255);
  // One colour everywhere: no boundary.
  EXPECT_EQ(cv::countNonZero(render_for_extraction(cv::Mat(50, 50, CV_8UC1, cv::Scalar(90)), options) != 255), 0);
}

TEST(BinaryRendering, ImageWithoutInkRendersFlat) {
  const cv::Mat blank(40, 60, CV_8UC1, cv::Scalar(255));
  const cv::Mat rendered = render_for_extraction(blank, distance_options(0.05));
  EXPECT_EQ(cv::countNonZero(rendered != 255), 0);
}

TEST(BinaryRendering, BadOptionsAreErrorsNamingTheField) {
  EXPECT_THROW(parse_binary_rendering("dt"), Error);
  for (const double range : {0.0, -0.1, 1.5, std::nan("")}) {
    EXPECT_THROW(distance_options(range).check(), Error) << range;
  }
  try {
    make_extractor("sift", Params::parse({"render_range=0"}), {});
    FAIL() << "render_range=0 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("render_range"), std::string::npos) << e.what();
  }
}

TEST(BinaryRendering, IsPartOfTheExtractorSignature) {
  const auto automatic = make_extractor("sift", {}, {});
  const auto none = make_extractor("sift", Params::parse({"render=none"}), {});
  const auto distance = make_extractor("sift", Params::parse({"render=distance"}), {});
  EXPECT_NE(automatic->signature().find("render=auto"), std::string::npos);
  EXPECT_EQ(none->signature().find("render"), std::string::npos);
  EXPECT_NE(distance->signature().find("render=distance"), std::string::npos);
  EXPECT_NE(automatic->signature(), distance->signature());
}

// Outlines of random rectangles and circles, 1 px black on white: a two-valued drawing
// like segment borders.
cv::Mat random_outlines(uint64_t seed) {
  Random random(seed);
  cv::Mat image(480, 640, CV_8UC1, cv::Scalar(255));
  for (int i = 0; i < 40; ++i) {
    const cv::Point a(static_cast<int>(random.uniform() * 600), static_cast<int>(random.uniform() * 440));
    const int w = 20 + static_cast<int>(random.uniform() * 120), h = 20 + static_cast<int>(random.uniform() * 120);
    if (i % 2) {
      cv::rectangle(image, cv::Rect(a, cv::Size(w, h)), cv::Scalar(0), 1);
    } else {
      cv::circle(image, a, w / 2, cv::Scalar(0), 1);
    }
  }
  return image;
}

TEST(BinaryRendering, RenderedDrawingsMatchTheirShiftedCopyAtTheRightPlace) {
  // Keypoints are detected on the rendering but reported in the drawing's pixels: a copy
  // shifted by (7, 4) must match with that offset.
  const cv::Mat drawing = random_outlines(3);
  cv::Mat shifted(drawing.size(), CV_8UC1, cv::Scalar(255));
  const cv::Size kept(drawing.cols - 7, drawing.rows - 4);
  drawing(cv::Rect(cv::Point(0, 0), kept)).copyTo(shifted(cv::Rect(cv::Point(7, 4), kept)));
  const auto extractor = make_extractor("sift", Params::parse({"render=distance", "render_range=0.01"}), {});
  const Features a = extractor->extract(drawing);
  const Features b = extractor->extract(shifted);
  const std::vector<Match> matches = match_features(a, b, MatcherOptions::for_extractor("sift"));
  ASSERT_GE(matches.size(), 20u);
  int correct = 0;
  for (const Match& m : matches) {
    const Keypoint& p = a.keypoints[m.query];
    const Keypoint& q = b.keypoints[m.reference];
    correct += std::hypot(q.x - p.x - 7, q.y - p.y - 4) < 1.5;
  }
  EXPECT_GT(correct, 0.8 * static_cast<double>(matches.size()));
}

}  // namespace
}  // namespace obscura
