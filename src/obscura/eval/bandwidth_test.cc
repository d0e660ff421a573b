#include "obscura/eval/bandwidth.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "obscura/io/image_codec.h"

namespace obscura {
namespace {

cv::Mat border_image() {
  cv::Mat image(480, 640, CV_8UC1, cv::Scalar(255));
  for (int k = 0; k < 12; ++k) cv::circle(image, {50 * k + 30, 40 * k + 20}, 25 + 3 * k, cv::Scalar(0), 2);
  return image;
}

TEST(Bandwidth, TwoValuedImagesGetTheBilevelEncodings) {
  const cv::Mat borders = border_image();
  const nlohmann::json bytes = query_encoding_bytes(borders);
  EXPECT_EQ(bytes["png"], encode_image(borders, ImageFormat::png).size());
  EXPECT_EQ(bytes["bilevel_png"], encode_image(borders, ImageFormat::bilevel_png).size());
  EXPECT_EQ(bytes["pbm_zst"], encode_image(borders, ImageFormat::pbm_zst).size());
  EXPECT_LT(bytes["bilevel_png"].get<size_t>(), bytes["png"].get<size_t>());

  cv::Mat colour;
  cv::cvtColor(borders, colour, cv::COLOR_GRAY2BGR);
  colour.at<cv::Vec3b>(5, 5) = {10, 200, 30};
  const nlohmann::json colour_bytes = query_encoding_bytes(colour);
  EXPECT_TRUE(colour_bytes["bilevel_png"].is_null());
  EXPECT_TRUE(colour_bytes["pbm_zst"].is_null());
  EncodeOptions q80;
  q80.jpeg_quality = 80;
  EXPECT_EQ(colour_bytes["jpg_q80"], encode_image(colour, ImageFormat::jpg, q80).size());
}

TEST(Bandwidth, FeatureCostFollowsDescriptorLength) {
  const nlohmann::json cost = feature_bytes(1000);
  // Half-precision values plus two half-precision coordinates per feature.
  EXPECT_EQ(cost["sift"]["bytes_per_feature"], 128 * 2 + 4);
  EXPECT_EQ(cost["sift"]["bytes"], 260000);
  EXPECT_EQ(cost["xfeat"]["bytes"], 132000);
}

TEST(Bandwidth, SummaryAveragesOverQueriesThatHaveEachEncoding) {
  const std::vector<nlohmann::json> details = {
      {{"query_bytes", {{"jpg_q80", 100}, {"png", 300}, {"bilevel_png", 10}, {"pbm_zst", nullptr}}}},
      {{"query_bytes", {{"jpg_q80", 200}, {"png", 500}, {"bilevel_png", nullptr}, {"pbm_zst", nullptr}}}},
      {{"inliers", 3}},  // from an older run: no sizes
  };
  const nlohmann::json map = {{"images", 1000.0}, {"labels", 50.0}};
  const nlohmann::json summary = bandwidth_summary(details, map);
  EXPECT_EQ(summary["queries"], 2);
  EXPECT_DOUBLE_EQ(summary["mean_query_bytes"]["jpg_q80"].get<double>(), 150);
  EXPECT_DOUBLE_EQ(summary["mean_query_bytes"]["png"].get<double>(), 400);
  EXPECT_DOUBLE_EQ(summary["mean_query_bytes"]["bilevel_png"].get<double>(), 10);
  EXPECT_TRUE(summary["mean_query_bytes"]["pbm_zst"].is_null());
  EXPECT_EQ(summary["map_bytes_per_reference"], map);
  EXPECT_TRUE(bandwidth_summary({details[2]}, map).is_null());

  const auto table = bandwidth_table(summary);
  ASSERT_TRUE(table.has_value());
  bool found_labels = false;
  for (const auto& row : table->rows) found_labels = found_labels || row[0] == "map per reference: labels";
  EXPECT_TRUE(found_labels);
  EXPECT_FALSE(bandwidth_table(nullptr).has_value());
}

}  // namespace
}  // namespace obscura
