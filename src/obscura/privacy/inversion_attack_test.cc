#include "obscura/privacy/inversion_attack.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/privacy/image_quality.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

// Obfuscates a real photo, stores it as `obscura obfuscate` does (JPEG 95) and lets the
// attacker invert what came back.
struct Attempt {
  cv::Mat original, obfuscated, reconstruction;
  std::string attack;
};

Attempt attack(const std::string& scheme_text) {
  Attempt attempt;
  attempt.original = read_image(testing::shared_data_dir() / "lund/images/03.jpg");
  const auto obfuscator = make_obfuscator(ObfuscationScheme::parse(scheme_text), testing::shared_models_dir());
  const cv::Mat output = obfuscator->apply(attempt.original, {testing::shared_models_dir(), 0, "03.jpg"}).image;
  attempt.obfuscated = decode_image(encode_image(output, ImageFormat::jpg));
  const Reconstruction reconstruction = invert_obfuscation(obfuscator->scheme(), attempt.obfuscated);
  attempt.reconstruction = reconstruction.image;
  attempt.attack = reconstruction.attack;
  return attempt;
}

TEST(InversionAttack, WienerDeconvolutionSharpensBlur) {
  OBSCURA_REQUIRE_DATA();
  const Attempt attempt = attack("blur(ksize=41)");
  EXPECT_EQ(attempt.attack, "wiener");
  ASSERT_EQ(attempt.reconstruction.size(), attempt.original.size());
  ASSERT_EQ(attempt.reconstruction.type(), attempt.original.type());
  EXPECT_GT(psnr(attempt.reconstruction, attempt.original), psnr(attempt.obfuscated, attempt.original) + 0.5);
  EXPECT_GT(ssim(attempt.reconstruction, attempt.original), ssim(attempt.obfuscated, attempt.original));
}

TEST(InversionAttack, BicubicUpsamplingSmoothsPixelization) {
  OBSCURA_REQUIRE_DATA();
  const Attempt attempt = attack("pixelize(factor=10)");
  EXPECT_EQ(attempt.attack, "bicubic");
  EXPECT_GT(psnr(attempt.reconstruction, attempt.original), psnr(attempt.obfuscated, attempt.original) + 0.5);
  EXPECT_GT(ssim(attempt.reconstruction, attempt.original), ssim(attempt.obfuscated, attempt.original));
}

TEST(InversionAttack, WienerUndoesABlurOfKnownSigmaOnSyntheticDetail) {
  // Bars of several widths: detail a Gaussian of sigma 2 smears and the filter restores.
  cv::Mat image(128, 128, CV_8UC1, cv::Scalar(60));
  for (int x = 8; x < 120; x += 12) image.colRange(x, x + 1 + x / 24).setTo(200);
  cv::Mat blurred;
  cv::GaussianBlur(image, blurred, cv::Size(0, 0), 2.0, 2.0, cv::BORDER_REFLECT_101);
  const cv::Mat restored = wiener_deblur(blurred, 2.0, 1e-3);
  EXPECT_GT(psnr(restored, image), psnr(blurred, image) + 2);
  EXPECT_THROW(wiener_deblur(blurred, 0, 1e-3), Error);
}

TEST(InversionAttack, TwoValuedOutputsHaveNoInverse) {
  const cv::Mat borders(40, 50, CV_8UC1, cv::Scalar(255));
  const Reconstruction reconstruction =
      invert_obfuscation(resolve_scheme(ObfuscationScheme::parse("canny")), borders);
  EXPECT_EQ(reconstruction.attack, "none");
  EXPECT_EQ(cv::norm(reconstruction.image, borders, cv::NORM_INF), 0);
  InversionOptions bad;
  bad.noise_to_signal = 0;
  EXPECT_THROW(invert_obfuscation(resolve_scheme(ObfuscationScheme::parse("blur")), borders, bad), Error);
}

}  // namespace
}  // namespace obscura
