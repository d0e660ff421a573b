// edges-ldc on images the letterboxed network input cannot hold.

#include <gtest/gtest.h>

#include "obscura/obfuscation/obfuscator.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

// A 20x20000 image scales to 0x480 in the 640x480 input; OpenCV's resize used to assert.
TEST(EdgesLdc, ElongatedImageGetsAClearMessageNotAnOpenCvAssertion) {
  OBSCURA_REQUIRE_MODELS();
  const auto obfuscator = make_obfuscator(ObfuscationScheme::parse("edges-ldc"), testing::shared_models_dir());
  const cv::Mat tall(20000, 20, CV_8UC3, cv::Scalar(90, 120, 200));
  try {
    obfuscator->apply(tall, {testing::shared_models_dir(), 0, "tall.png"});
    FAIL() << "expected an error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("edges-ldc: a 20x20000 image is too elongated"), std::string::npos) << message;
  } catch (const cv::Exception& e) {
    FAIL() << "raw OpenCV error: " << e.what();
  }
  // An ordinary aspect ratio still works and keeps the size.
  const cv::Mat wide(300, 900, CV_8UC3, cv::Scalar(10, 200, 30));
  EXPECT_EQ(obfuscator->apply(wide, {testing::shared_models_dir(), 0, "wide.png"}).image.size(), wide.size());
}

}  // namespace
}  // namespace obscura
