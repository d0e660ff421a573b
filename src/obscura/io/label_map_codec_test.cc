#include "obscura/io/label_map_codec.h"

#include <cstring>

#include <gtest/gtest.h>
#include <zstd.h>

#include "obscura/util/error.h"
#include "obscura/util/sha256.h"

namespace obscura {
namespace {

TEST(LabelMapCodec, RoundTripsAndDetectsCorruption) {
  cv::Mat labels(48, 64, CV_32S);
  for (int y = 0; y < labels.rows; ++y) {
    for (int x = 0; x < labels.cols; ++x) labels.at<int32_t>(y, x) = (x / 10) + 7 * (y / 12);
  }
  const std::string blob = encode_label_map(labels);
  EXPECT_LT(blob.size(), labels.total());  // compresses well below 4 bytes a pixel
  const cv::Mat back = decode_label_map(blob, "test");
  EXPECT_EQ(cv::countNonZero(back != labels), 0);

  std::string corrupt = blob;
  corrupt[corrupt.size() - 3] ^= 0x40;
  EXPECT_THROW(decode_label_map(corrupt, "test"), Error);
  EXPECT_THROW(decode_label_map(blob.substr(0, 10), "test"), Error);
  EXPECT_THROW(decode_label_map(blob, "test", 100), Error);
}

TEST(LabelMapCodec, ZstdChecksumCatchesACorruptPayload) {
  cv::Mat labels(40, 50, CV_32S);
  for (int y = 0; y < labels.rows; ++y) {
    for (int x = 0; x < labels.cols; ++x) labels.at<int32_t>(y, x) = (x * 7 + y * 13) % 97;
  }
  const std::string blob = encode_label_map(labels);
  // Flipping a byte anywhere after the header either breaks the frame or the checksum.
  for (size_t offset = 16; offset < blob.size(); offset += 5) {
    std::string corrupt = blob;
    corrupt[offset] ^= 0x01;
    bool detected_or_harmless = false;
    try {
      const cv::Mat back = decode_label_map(corrupt, "test");
      detected_or_harmless = cv::countNonZero(back != labels) == 0;  // an unchanged result is harmless
    } catch (const Error& e) {
      detected_or_harmless = std::string(e.what()).find("test: label map blob") == 0;
    }
    EXPECT_TRUE(detected_or_harmless) << "byte " << offset;
  }
}

// Maps written before the zstd checksum (version 01: a SHA-256 prefix) stay readable.
TEST(LabelMapCodec, ReadsVersion1Blobs) {
  cv::Mat labels(12, 20, CV_32S);
  for (int y = 0; y < labels.rows; ++y) {
    for (int x = 0; x < labels.cols; ++x) labels.at<int32_t>(y, x) = x / 5 + 4 * (y / 6);
  }
  std::string compressed(ZSTD_compressBound(labels.total() * 4), '\0');
  compressed.resize(ZSTD_compress(compressed.data(), compressed.size(), labels.data, labels.total() * 4, 3));
  std::string blob = "OBSLBL01";
  const int32_t size[2] = {labels.cols, labels.rows};
  blob.append(reinterpret_cast<const char*>(size), sizeof(size));
  blob += sha256_hex(compressed).substr(0, 8) + compressed;
  EXPECT_EQ(cv::countNonZero(decode_label_map(blob, "old") != labels), 0);
  blob[blob.size() - 2] ^= 0x10;
  EXPECT_THROW(decode_label_map(blob, "old"), Error);
  EXPECT_THROW(decode_label_map("OBSLBL99" + blob.substr(8), "future"), Error);
}

}  // namespace
}  // namespace obscura
