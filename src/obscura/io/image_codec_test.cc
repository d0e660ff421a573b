#include "obscura/io/image_codec.h"

#include <filesystem>

#include <gtest/gtest.h>
#include <zstd.h>

#include <opencv2/imgproc.hpp>

#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

fs::path fountain_image() {
  return testing::shared_data_dir() / "strecha/fountain-P11/images/0000.jpg";
}

// A two-valued image with structure from a real photo: thresholded gradients.
cv::Mat real_two_valued(const cv::Mat& photo) {
  cv::Mat grey, edges;
  cv::cvtColor(photo, grey, cv::COLOR_BGR2GRAY);
  cv::Canny(grey, edges, 80, 160);
  return 255 - edges;
}

cv::Mat random_two_valued(int width, int height, uint64_t seed) {
  Random random(seed);
  cv::Mat image(height, width, CV_8UC1);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) image.at<uint8_t>(y, x) = random.uniform() < 0.3 ? 0 : 255;
  }
  return image;
}

bool identical(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// CRC-32 as PNG defines it (reflected, polynomial 0xEDB88320).
uint32_t crc32(std::string_view bytes) {
  uint32_t crc = 0xFFFFFFFFu;
  for (const char ch : bytes) {
    crc ^= static_cast<uint8_t>(ch);
    for (int bit = 0; bit < 8; ++bit) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(ImageCodec, FormatNames) {
  EXPECT_EQ(parse_image_format("bilevel-png"), ImageFormat::bilevel_png);
  EXPECT_EQ(parse_image_format("pbm-zst"), ImageFormat::pbm_zst);
  EXPECT_EQ(image_format_extension(ImageFormat::pbm_zst), ".pbm.zst");
  EXPECT_NE(error_of([] { parse_image_format("gif"); }).find("expected jpg, png"), std::string::npos);
}

TEST(ImageCodec, BilevelFormatsRoundTripBitExactly) {
  // Odd widths exercise the padding bits of the last byte of each row.
  for (const auto& [width, height] : std::vector<std::pair<int, int>>{{1, 1}, {13, 7}, {64, 3}, {333, 211}}) {
    const cv::Mat image = random_two_valued(width, height, width * 31 + height);
    for (ImageFormat format : {ImageFormat::bilevel_png, ImageFormat::pbm_zst}) {
      const cv::Mat decoded = decode_image(encode_image(image, format));
      EXPECT_TRUE(identical(image, decoded)) << image_format_name(format) << " " << width << "x" << height;
      EXPECT_TRUE(is_lossless(format)) << image_format_name(format);
    }
  }
}

TEST(ImageCodec, BilevelRealImageIsSmallAndExact) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat edges = real_two_valued(read_image(fountain_image()));
  const std::string png = encode_image(edges, ImageFormat::bilevel_png);
  const std::string pbm = encode_image(edges, ImageFormat::pbm_zst);
  const std::string jpg = encode_image(edges, ImageFormat::jpg);
  EXPECT_TRUE(identical(edges, decode_image(png)));
  EXPECT_TRUE(identical(edges, decode_image(pbm)));
  // PNG header: bit depth (byte 24) 1, colour type (byte 25) 0 = grey.
  EXPECT_EQ(static_cast<int>(png[24]), 1);
  EXPECT_EQ(static_cast<int>(png[25]), 0);
  // One bit per pixel: far below the raw 8-bit size, and below JPEG.
  EXPECT_LT(png.size(), edges.total() / 8);
  EXPECT_LT(png.size(), jpg.size());
  EXPECT_LT(pbm.size(), jpg.size());
}

TEST(ImageCodec, PngRoundTripsColourGreyAnd16Bit) {
  Random random(5);
  cv::Mat colour(37, 53, CV_8UC3), grey(37, 53, CV_8UC1), deep(37, 53, CV_16UC1);
  for (int y = 0; y < 37; ++y) {
    for (int x = 0; x < 53; ++x) {
      colour.at<cv::Vec3b>(y, x) = cv::Vec3b(random.uniform_index(256), random.uniform_index(256),
                                            random.uniform_index(256));
      grey.at<uint8_t>(y, x) = random.uniform_index(256);
      deep.at<uint16_t>(y, x) = random.uniform_index(65536);
    }
  }
  EXPECT_TRUE(is_lossless(ImageFormat::png));
  EXPECT_TRUE(identical(colour, decode_image(encode_image(colour, ImageFormat::png))));
  EXPECT_TRUE(identical(grey, decode_image(encode_image(grey, ImageFormat::png))));
  DecodeOptions keep;
  keep.keep_16bit = true;
  EXPECT_TRUE(identical(deep, decode_image(encode_image(deep, ImageFormat::png), keep)));
  // Without keep_16bit the samples come back scaled to 8 bits.
  EXPECT_EQ(decode_image(encode_image(deep, ImageFormat::png)).type(), CV_8UC1);
}

TEST(ImageCodec, JpegRoundTripIsClose) {
  OBSCURA_REQUIRE_DATA();
  const cv::Mat photo = read_image(fountain_image());
  ASSERT_EQ(photo.type(), CV_8UC3);
  EXPECT_EQ(photo.size(), cv::Size(1536, 1024));
  const cv::Mat decoded = decode_image(encode_image(photo, ImageFormat::jpg));
  ASSERT_EQ(decoded.size(), photo.size());
  EXPECT_GT(cv::PSNR(photo, decoded), 35.0);
  EXPECT_FALSE(is_lossless(ImageFormat::jpg));  // so the localizer sends a query through it
}

TEST(ImageCodec, BilevelEncodingRefusesOtherValues) {
  cv::Mat grey(8, 8, CV_8UC1, cv::Scalar(255));
  grey.at<uint8_t>(3, 3) = 128;
  EXPECT_NE(error_of([&] { encode_image(grey, ImageFormat::bilevel_png); }).find("two-valued"),
            std::string::npos);
  const cv::Mat colour(8, 8, CV_8UC3, cv::Scalar(255, 255, 255));
  EXPECT_NE(error_of([&] { encode_image(colour, ImageFormat::pbm_zst); }).find("two-valued"),
            std::string::npos);
}

TEST(ImageCodec, BadBytesGiveClearErrors) {
  EXPECT_NE(error_of([] { decode_image("", {}, "a.jpg"); }).find("a.jpg: empty file"), std::string::npos);
  EXPECT_NE(error_of([] { decode_image("hello, world\n", {}, "notes.jpg"); }).find("notes.jpg: not an image"),
            std::string::npos);
  DecodeOptions strict;
  strict.allow_other_formats = false;
  EXPECT_NE(error_of([&] { decode_image("BM garbage", strict, "x.bmp"); }).find("not a JPEG, PNG"),
            std::string::npos);
}

TEST(ImageCodec, TruncatedAndCorruptJpegAreRefused) {
  OBSCURA_REQUIRE_DATA();
  const std::string bytes = read_file(fountain_image());
  const std::string truncated = bytes.substr(0, bytes.size() / 2);
  EXPECT_NE(error_of([&] { decode_image(truncated, {}, "cut.jpg"); }).find("cut.jpg: truncated or corrupt JPEG"),
            std::string::npos);
  EXPECT_NE(error_of([&] { decode_image(bytes.substr(0, 300), {}, "head.jpg"); }).find("head.jpg"),
            std::string::npos);
  // A restart marker where entropy-coded data should continue.
  std::string corrupt = bytes;
  const size_t middle = corrupt.size() / 2;
  corrupt[middle] = static_cast<char>(0xFF);
  corrupt[middle + 1] = static_cast<char>(0xD0);
  EXPECT_NE(error_of([&] { decode_image(corrupt, {}, "bad.jpg"); }).find("bad.jpg: truncated or corrupt JPEG"),
            std::string::npos);
}

TEST(ImageCodec, TruncatedAndCorruptPngAreRefused) {
  const cv::Mat image = random_two_valued(120, 80, 3);
  const std::string png = encode_image(image, ImageFormat::png);
  EXPECT_NE(error_of([&] { decode_image(png.substr(0, png.size() - 20), {}, "cut.png"); }).find("cut.png: corrupt PNG"),
            std::string::npos);
  std::string corrupt = png;
  corrupt[png.size() / 2] ^= 0x55;  // breaks the IDAT CRC
  EXPECT_NE(error_of([&] { decode_image(corrupt, {}, "bad.png"); }).find("bad.png: corrupt PNG"), std::string::npos);
}

TEST(ImageCodec, TruncatedAndForgedPbmZstAreRefused) {
  const cv::Mat image = random_two_valued(100, 60, 4);
  const std::string good = encode_image(image, ImageFormat::pbm_zst);
  EXPECT_NE(error_of([&] { decode_image(good.substr(0, good.size() / 2), {}, "cut.pbm.zst"); }).find("truncated"),
            std::string::npos);
  // A valid header whose raster runs on: the decoder stops at the expected size.
  std::string pbm = "P4\n8 2\n";
  pbm += std::string(100, '\x55');
  std::string frame(ZSTD_compressBound(pbm.size()), '\0');
  frame.resize(ZSTD_compress(frame.data(), frame.size(), pbm.data(), pbm.size(), 3));
  EXPECT_NE(error_of([&] { decode_image(frame, {}, "long.pbm.zst"); }).find("continue past"), std::string::npos);
}

TEST(ImageCodec, HugeHeadersAreRefusedBeforeAllocation) {
  DecodeOptions options;
  options.max_pixels = 100'000'000;
  // PBM+zstd: a 20000x20000 header followed by a few bytes; the raster would be 50 MB.
  {
    const std::string pbm = "P4\n20000 20000\n" + std::string(16, '\0');
    std::string frame(ZSTD_compressBound(pbm.size()), '\0');
    frame.resize(ZSTD_compress(frame.data(), frame.size(), pbm.data(), pbm.size(), 3));
    EXPECT_NE(error_of([&] { decode_image(frame, options, "big.pbm.zst"); }).find("more than the limit"),
              std::string::npos);
    EXPECT_NE(error_of([&] { decode_image(pbm, options, "big.pbm"); }).find("more than the limit"),
              std::string::npos);
  }
  // PNG: rewrite IHDR's width and height (the CRC check comes after the size check).
  {
    std::string png = encode_image(random_two_valued(16, 16, 1), ImageFormat::bilevel_png);
    for (int i : {16, 20}) {
      png[i] = 0;
      png[i + 1] = 0;
      png[i + 2] = static_cast<char>(20000 >> 8);
      png[i + 3] = static_cast<char>(20000 & 0xFF);
    }
    // IHDR's CRC covers bytes 12..28 (type and data); rewrite it so only the size is wrong.
    const uint32_t crc = crc32(std::string_view(png).substr(12, 17));
    for (int k = 0; k < 4; ++k) png[29 + k] = static_cast<char>(crc >> (24 - 8 * k));
    EXPECT_NE(error_of([&] { decode_image(png, options, "big.png"); }).find("20000x20000 pixels, more than the limit"),
              std::string::npos);
  }
  // JPEG: rewrite the SOF0 frame size.
  {
    std::string jpg = encode_image(cv::Mat(16, 16, CV_8UC3, cv::Scalar(1, 2, 3)), ImageFormat::jpg);
    const size_t sof = jpg.find("\xFF\xC0");
    ASSERT_NE(sof, std::string::npos);
    for (size_t i : {sof + 5, sof + 7}) {
      jpg[i] = static_cast<char>(20000 >> 8);
      jpg[i + 1] = static_cast<char>(20000 & 0xFF);
    }
    EXPECT_NE(error_of([&] { decode_image(jpg, options, "big.jpg"); }).find("20000x20000 pixels, more than the limit"),
              std::string::npos);
    EXPECT_TRUE(has_image_signature(jpg));
    EXPECT_FALSE(has_image_signature("{\"not\": \"an image\"}"));
    // Its own type, so a server answers "too large" rather than "corrupt".
    EXPECT_THROW(decode_image(jpg, options, "big.jpg"), PixelLimitError);
  }
}

TEST(ImageCodec, ReadImageNamesThePath) {
  const fs::path dir = testing::temp_dir("image_codec");
  write_file_atomic(dir / "empty.png", "");
  EXPECT_NE(error_of([&] { read_image(dir / "empty.png"); }).find("empty.png: empty file"), std::string::npos);
  EXPECT_NE(error_of([&] { read_image(dir / "missing.png"); }).find("missing.png"), std::string::npos);
  const cv::Mat image = random_two_valued(40, 30, 2);
  write_image(dir / "ok.png", image, ImageFormat::bilevel_png);
  EXPECT_TRUE(identical(image, read_image(dir / "ok.png")));
}

}  // namespace
}  // namespace obscura
