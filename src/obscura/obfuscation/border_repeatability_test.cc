#include "obscura/obfuscation/border_repeatability.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>
#include <opencv2/ximgproc.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/obfuscation/connected_segments.h"
#include "obscura/obfuscation/label_rendering.h"
#include "obscura/obfuscation/segmenter.h"
#include "obscura/testing/testing.h"

namespace obscura {
namespace {

double kappa(const RepeatabilityResult& r) { return (r.score - r.chance) / (1.0 - r.chance); }

// Strecha views at half size (768x512) keep the tests fast.
cv::Mat strecha_view(const char* name) {
  cv::Mat image = read_image(testing::shared_data_dir() / "strecha/fountain-P11/images" / name);
  cv::resize(image, image, cv::Size(), 0.5, 0.5, cv::INTER_AREA);
  return image;
}

TEST(BorderRepeatability, ShiftedViewScoresPerfectlyAndWrongBordersDoNot) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat a = strecha_view("0004.jpg");
  // A second "view": the same image moved by (23, -11) px.
  cv::Mat b;
  const cv::Matx23d shift(1, 0, 23, 0, 1, -11);
  cv::warpAffine(a, b, shift, a.size(), cv::INTER_NEAREST, cv::BORDER_REPLICATE);
  RepeatabilityOptions options;
  const auto correspondences = local_correspondences(a, b, options);
  ASSERT_GT(correspondences.size(), 200u);
  // The local maps recover the shift (a few points on the replicated border may not).
  size_t right = 0;
  for (const LocalCorrespondence& c : correspondences) {
    right += std::abs(c.b.x - c.a.x - 23) < 1 && std::abs(c.b.y - c.a.y + 11) < 1 &&
             std::abs(c.affine(0, 0) - 1) < 0.05 && std::abs(c.affine(0, 1)) < 0.05;
  }
  EXPECT_GT(right, 0.98 * correspondences.size());
  const cv::Mat labels = segment_image(a, SegmenterOptions::preset(Granularity::fine));
  const cv::Mat borders_a = render_borders(labels, 1);
  cv::Mat borders_b;
  cv::warpAffine(borders_a, borders_b, shift, a.size(), cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(255));
  const RepeatabilityResult same = border_repeatability(correspondences, borders_a, borders_b, options);
  EXPECT_GT(same.score, 0.97);
  EXPECT_LT(same.chance, 0.5);
  // Unshifted borders in view B are wrong by 25 px (3 window radii): close to chance.
  const RepeatabilityResult wrong = border_repeatability(correspondences, borders_a, borders_a, options);
  EXPECT_LT(wrong.score, same.chance + 0.15);
}

// The segmenter is built for repeatability across views; check it is more repeatable
// than the classical alternatives on neighbouring real views.
TEST(BorderRepeatability, SegmenterBeatsSlicAndGraphSegmentationAcrossViews) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat a = strecha_view("0003.jpg");
  const cv::Mat b = strecha_view("0004.jpg");
  RepeatabilityOptions options;
  const auto correspondences = local_correspondences(a, b, options);
  ASSERT_GT(correspondences.size(), 200u);
  const auto score = [&](auto segment) {
    return border_repeatability(correspondences, render_borders(segment(a), 1), render_borders(segment(b), 1), options);
  };
  const RepeatabilityResult ours =
      score([](const cv::Mat& image) { return segment_image(image, SegmenterOptions::preset(Granularity::fine)); });
  const RepeatabilityResult slic = score([](const cv::Mat& image) {
    cv::Mat lab, labels;
    cv::cvtColor(image, lab, cv::COLOR_BGR2Lab);
    auto slic = cv::ximgproc::createSuperpixelSLIC(lab, cv::ximgproc::SLICO, 20);
    slic->iterate(10);
    slic->enforceLabelConnectivity();
    slic->getLabels(labels);
    return relabel_connected(labels);
  });
  const RepeatabilityResult graph = score([](const cv::Mat& image) {
    cv::Mat labels;
    cv::ximgproc::segmentation::createGraphSegmentation(0.8, 300, 400)->processImage(image, labels);
    return relabel_connected(labels);
  });
  EXPECT_GT(ours.score, ours.chance + 0.3);
  EXPECT_GT(kappa(ours), kappa(slic) + 0.2);
  EXPECT_GT(kappa(ours), kappa(graph) + 0.05);
}

}  // namespace
}  // namespace obscura
