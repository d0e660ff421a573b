#include "obscura/service/privacy_guard.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/service/service_error.h"
#include "obscura/testing/testing.h"

namespace obscura {
namespace {

// A real photo, downscaled so the obfuscations below stay fast.
cv::Mat photo() {
  cv::Mat image = read_image(testing::shared_data_dir() / "lund/images/01.jpg");
  cv::resize(image, image, {}, 0.5, 0.5, cv::INTER_AREA);
  return image;
}

ObfuscationScheme scheme(const std::string& text) { return resolve_scheme(ObfuscationScheme::parse(text)); }

cv::Mat obfuscate(const cv::Mat& image, const ObfuscationScheme& scheme) {
  return make_obfuscator(scheme, testing::shared_models_dir())->apply(image, {testing::shared_models_dir(), 0, "01.jpg"}).image;
}

// The reason of a refusal, or "" when the image is accepted.
std::string refusal(const cv::Mat& image, const ObfuscationScheme& scheme) {
  try {
    check_query_in_scheme(image, query_form(scheme), scheme.to_string());
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.type(), ServiceErrorType::kNotInScheme);
    return e.what();
  }
  return "";
}

TEST(PrivacyGuard, QueryFormFollowsTheScheme) {
  EXPECT_EQ(query_form(scheme("canny")), QueryForm::kTwoValued);
  EXPECT_EQ(query_form(scheme("edges-ldc")), QueryForm::kTwoValued);
  EXPECT_EQ(query_form(scheme("segment(render=borders)")), QueryForm::kTwoValued);
  EXPECT_EQ(query_form(scheme("segment(render=masks)")), QueryForm::kPiecewiseConstant);
  EXPECT_EQ(query_form(scheme("original")), QueryForm::kUnconstrained);
  EXPECT_EQ(query_form(scheme("pixelize")), QueryForm::kUnconstrained);
}

// Issue 18, defect 4: the scheme was checked only after decoding, so a costly JPEG was
// decoded even for a map that can never accept one.
TEST(PrivacyGuard, JpegIsRefusedForLosslessSchemesFromItsBytes) {
  cv::Mat image(32, 32, CV_8UC1, cv::Scalar(255));
  const std::string jpeg = encode_image(image, ImageFormat::jpg);
  const std::string png = encode_image(image, ImageFormat::bilevel_png);
  for (const char* lossless : {"canny", "segment(render=masks)"}) {
    const ObfuscationScheme s = scheme(lossless);
    EXPECT_THROW(check_query_encoding_in_scheme(jpeg, query_form(s), s.to_string()), ServiceError) << lossless;
    EXPECT_NO_THROW(check_query_encoding_in_scheme(png, query_form(s), s.to_string())) << lossless;
  }
  const ObfuscationScheme blur = scheme("blur");
  EXPECT_NO_THROW(check_query_encoding_in_scheme(jpeg, query_form(blur), blur.to_string()));
}

TEST(PrivacyGuard, PhotoSentToABordersMapIsRefusedWithAReason) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat image = photo();
  for (const std::string text : {"canny", "segment(granularity=coarse,render=borders)"}) {
    const ObfuscationScheme borders = scheme(text);
    const std::string reason = refusal(image, borders);
    EXPECT_NE(reason.find("3 channel(s)"), std::string::npos) << reason;
    EXPECT_NE(reason.find("distinct values"), std::string::npos) << reason;
    cv::Mat grey;
    cv::cvtColor(image, grey, cv::COLOR_BGR2GRAY);
    EXPECT_NE(refusal(grey, borders).find("1 channel(s)"), std::string::npos);
    // The photo thresholded at its median is two-valued but not lines.
    cv::Mat thresholded;
    cv::threshold(grey, thresholded, cv::mean(grey)[0], 255, cv::THRESH_BINARY);
    EXPECT_NE(refusal(thresholded, borders).find("thresholded photograph"), std::string::npos);
    // What the scheme really makes passes, also after the lossless round trip a client does.
    const cv::Mat obfuscated = obfuscate(image, borders);
    EXPECT_EQ(refusal(obfuscated, borders), "") << text;
    EXPECT_EQ(refusal(decode_image(encode_image(obfuscated, ImageFormat::pbm_zst)), borders), "") << text;
    // A lossy JPEG of it is not two-valued any more.
    EXPECT_NE(refusal(decode_image(encode_image(obfuscated, ImageFormat::jpg)), borders), "") << text;
  }
}

TEST(PrivacyGuard, PhotoSentToASegmentMaskMapIsRefused) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat image = photo();
  const ObfuscationScheme masks = scheme("segment(granularity=coarse,render=masks)");
  const std::string reason = refusal(image, masks);
  EXPECT_NE(reason.find("looks like a photograph"), std::string::npos) << reason;
  EXPECT_EQ(refusal(obfuscate(image, masks), masks), "");
  EXPECT_EQ(refusal(image, scheme("original")), "");
}

TEST(PrivacyGuard, StatisticsOfASyntheticImage) {
  cv::Mat image(10, 10, CV_8UC1, cv::Scalar(255));
  image.col(3).setTo(0);
  const QueryImageStatistics stats = query_image_statistics(image);
  EXPECT_EQ(stats.channels, 1);
  EXPECT_EQ(stats.distinct_values, 2);
  EXPECT_DOUBLE_EQ(stats.black_fraction, 0.1);
  EXPECT_DOUBLE_EQ(stats.equal_neighbour_fraction, 70.0 / 90.0);  // pairs (2,3) and (3,4) differ in each row
}

}  // namespace
}  // namespace obscura
