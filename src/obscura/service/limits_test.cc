#include "obscura/service/limits.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <zlib.h>

#include "obscura/service/service_error.h"

namespace obscura {
namespace {

ServiceErrorType error_type_of(std::string_view bytes, const RequestLimits& limits = {}) {
  try {
    decode_query_image(bytes, limits);
  } catch (const ServiceError& e) {
    return e.type();
  }
  ADD_FAILURE() << "decoded without an error";
  return ServiceErrorType::kInternal;
}

cv::Mat two_valued(int width, int height) {
  cv::Mat image(height, width, CV_8UC1, cv::Scalar(255));
  cv::line(image, {0, 0}, {width - 1, height - 1}, cv::Scalar(0));
  return image;
}

// A bilevel PNG whose IHDR claims width x height (with a valid CRC, so only the size is wrong).
std::string png_claiming(uint32_t width, uint32_t height) {
  std::string png = encode_image(two_valued(16, 16), ImageFormat::bilevel_png);
  for (const auto& [offset, value] : {std::pair{16, width}, std::pair{20, height}}) {
    for (int k = 0; k < 4; ++k) png[offset + k] = static_cast<char>(value >> (24 - 8 * k));
  }
  const uint32_t crc = crc32(0, reinterpret_cast<const Bytef*>(png.data() + 12), 17);
  for (int k = 0; k < 4; ++k) png[29 + k] = static_cast<char>(crc >> (24 - 8 * k));
  return png;
}

TEST(RequestLimits, CheckNamesTheOption) {
  RequestLimits limits;
  EXPECT_NO_THROW(limits.check());
  limits.max_pixels = 0;
  try {
    limits.check();
    ADD_FAILURE() << "max_pixels 0 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--max-pixels"), std::string::npos) << e.what();
  }
  limits = {};
  limits.max_top_k = 0;
  EXPECT_THROW(limits.check(), Error);
}

TEST(RequestLimits, ForgedHugeHeaderIsPayloadTooLargeBeforeDecoding) {
  const std::string bomb = png_claiming(20000, 20000);
  EXPECT_LT(bomb.size(), 200u);
  EXPECT_EQ(error_type_of(bomb), ServiceErrorType::kPayloadTooLarge);
  RequestLimits small;
  small.max_pixels = 100;
  EXPECT_EQ(error_type_of(encode_image(two_valued(16, 16), ImageFormat::pbm_zst), small),
            ServiceErrorType::kPayloadTooLarge);
}

TEST(RequestLimits, NonImagesAndCorruptImagesAreTypedApart) {
  EXPECT_EQ(error_type_of("{\"camera\": 1}"), ServiceErrorType::kUnsupportedMediaType);
  EXPECT_EQ(error_type_of("BM...."), ServiceErrorType::kUnsupportedMediaType);  // BMP: OpenCV-only, refused
  EXPECT_EQ(error_type_of(""), ServiceErrorType::kBadRequest);
  const std::string png = encode_image(two_valued(64, 48), ImageFormat::bilevel_png);
  EXPECT_EQ(error_type_of(png.substr(0, png.size() / 2)), ServiceErrorType::kBadRequest);
}

TEST(RequestLimits, AcceptedImagesDecodeExactly) {
  const cv::Mat image = two_valued(64, 48);
  for (const ImageFormat format : {ImageFormat::bilevel_png, ImageFormat::pbm_zst}) {
    const cv::Mat decoded = decode_query_image(encode_image(image, format), {});
    ASSERT_EQ(decoded.size(), image.size());
    EXPECT_EQ(cv::countNonZero(decoded != image), 0);
  }
}

}  // namespace
}  // namespace obscura
