#include "obscura/service/limits.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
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

// A progressive JPEG whose last scan is repeated `repeats` more times.
std::string jpeg_with_repeated_scans(int repeats) {
  cv::Mat image(64, 64, CV_8UC3);
  cv::randu(image, cv::Scalar::all(0), cv::Scalar::all(255));
  std::vector<uchar> encoded;
  cv::imencode(".jpg", image, encoded, {cv::IMWRITE_JPEG_PROGRESSIVE, 1});
  const std::string bytes(encoded.begin(), encoded.end());
  const size_t last_scan = bytes.rfind("\xFF\xDA");
  std::string out = bytes.substr(0, bytes.size() - 2);
  for (int i = 0; i < repeats; ++i) out += bytes.substr(last_scan, bytes.size() - 2 - last_scan);
  return out + "\xFF\xD9";
}

// Issue 18, defect 4: 2,000 repeated scans cost a worker 49 s of CPU.
TEST(RequestLimits, JpegWithMoreScansThanTheLimitIsRefused) {
  RequestLimits limits;
  limits.max_jpeg_scans = 64;
  try {
    decode_query_image(jpeg_with_repeated_scans(2000), limits);
    ADD_FAILURE() << "decoded 2000 scans";
  } catch (const ServiceError& e) {
    EXPECT_EQ(e.type(), ServiceErrorType::kBadRequest);
    EXPECT_NE(std::string(e.what()).find("more than 64 progressive scans"), std::string::npos) << e.what();
  }
  // An ordinary progressive JPEG (about ten scans) decodes.
  EXPECT_EQ(decode_query_image(jpeg_with_repeated_scans(0), limits).cols, 64);
}

TEST(RequestLimits, BodyFramingIsCheckedFromTheHead) {
  RequestLimits limits;
  limits.max_request_bytes = 1000;
  auto refusal = [&](const BodyFraming& framing) {
    try {
      check_body_framing(framing, limits);
    } catch (const ServiceError& e) {
      return http_status(e.type());
    }
    return 0;
  };
  EXPECT_EQ(refusal({"1000", std::nullopt, std::nullopt}), 0);
  EXPECT_EQ(refusal({std::nullopt, "chunked", std::nullopt}), 0);
  EXPECT_EQ(refusal({"1000", std::nullopt, "identity"}), 0);
  EXPECT_EQ(refusal({"1001", std::nullopt, std::nullopt}), 413);
  EXPECT_EQ(refusal({"-5", std::nullopt, std::nullopt}), 400);
  EXPECT_EQ(refusal({"+5", std::nullopt, std::nullopt}), 400);
  EXPECT_EQ(refusal({"5 5", std::nullopt, std::nullopt}), 400);
  EXPECT_EQ(refusal({"99999999999999999999999", std::nullopt, std::nullopt}), 400);
  EXPECT_EQ(refusal({std::nullopt, std::nullopt, std::nullopt}), 411);
  EXPECT_EQ(refusal({"10", "chunked", std::nullopt}), 400);
  EXPECT_EQ(refusal({std::nullopt, "gzip, chunked", std::nullopt}), 400);
  EXPECT_EQ(refusal({"10", std::nullopt, "gzip"}), 415);
  EXPECT_EQ(refusal({"10", std::nullopt, "br"}), 415);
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
