#pragma once

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "obscura/util/error.h"

namespace obscura {

// How obfuscated images are stored and sent. The two bilevel formats keep one bit per
// pixel and are only for two-valued images (every pixel 0 or 255): segment borders and
// edge maps are mostly white, so they compress far better than JPEG and stay exact.
enum class ImageFormat {
  jpg,          // baseline JPEG (lossy), colour or grey
  png,          // 8-bit PNG, colour or grey (16-bit grey for label maps)
  bilevel_png,  // PNG of bit depth 1 (libpng), white = 1
  pbm_zst,      // binary PBM (P4, black = 1) compressed with zstd
};

// Whether decoding gives back exactly the image that was encoded (every format but jpg).
bool is_lossless(ImageFormat format);

// "jpg" | "png" | "bilevel-png" | "pbm-zst"; throws naming the accepted names otherwise.
ImageFormat parse_image_format(std::string_view name);
std::string_view image_format_name(ImageFormat format);
// The file name ending for the format: ".jpg", ".png", ".png", ".pbm.zst".
std::string_view image_format_extension(ImageFormat format);

struct EncodeOptions {
  int jpeg_quality = 95;     // 1..100
  int png_compression = 6;   // zlib level 0..9 for 8/16-bit PNG
  int bilevel_compression = 9;  // zlib level for bilevel PNG (small, so the best level)
  int zstd_level = 19;       // 1..22 for pbm-zst
  void check() const;
};

// True when `image` is CV_8UC1 and every pixel is 0 or 255.
bool is_two_valued(const cv::Mat& image);

// Encodes CV_8UC1 / CV_8UC3 (BGR) images; png also takes CV_16UC1. The bilevel formats
// throw unless is_two_valued(image).
std::string encode_image(const cv::Mat& image, ImageFormat format, const EncodeOptions& options = {});

// Thrown by decode_image when a header claims more pixels than DecodeOptions::max_pixels,
// so a server can tell a refused decompression bomb from a corrupt image.
class PixelLimitError : public Error {
 public:
  using Error::Error;
};

struct DecodeOptions {
  // Images with more pixels are refused from their header, before any pixel buffer is
  // allocated (JPEG, PNG, PBM and PBM+zstd read their headers themselves).
  size_t max_pixels = 200'000'000;
  // Keep 16-bit PNG / TIFF samples (label maps); otherwise they are scaled to 8 bits.
  bool keep_16bit = false;
  // Also accept formats decoded by OpenCV (TIFF, BMP, WebP, PGM/PPM, ...). Their size is
  // checked only after decoding, so a server reading untrusted bytes turns this off.
  bool allow_other_formats = true;
  // A progressive JPEG may hold any number of scans, and each costs a pass over the
  // whole image: more than this is refused as corrupt while decoding. 0: no limit.
  int max_jpeg_scans = 0;
  void check() const;
};

// True when `bytes` start with the signature of JPEG, PNG, PBM (P4) or zstd: the inputs
// decode_image reads itself, checking the pixel count from the header.
bool has_image_signature(std::string_view bytes);
bool has_jpeg_signature(std::string_view bytes);

// Decodes bytes whose format is recognised from their signature: JPEG, PNG (any bit
// depth), PBM (P4), PBM+zstd, and with allow_other_formats whatever OpenCV reads.
// Returns CV_8UC1 for grey / bilevel sources (bilevel as 0 and 255), CV_8UC3 (BGR) for
// colour, CV_16UC1 for 16-bit grey with keep_16bit. Alpha is dropped. EXIF orientation
// is NOT applied: pixels come back in stored order, the order camera intrinsics and
// ground-truth poses refer to. Corrupt, truncated or empty input throws obscura::Error
// naming `name` and the problem; no decoder writes to stderr.
cv::Mat decode_image(std::string_view bytes, const DecodeOptions& options = {},
                     std::string_view name = "image");

// read_file + decode_image, with the path as the name.
cv::Mat read_image(const std::filesystem::path& path, const DecodeOptions& options = {});

// encode_image + write_file_atomic.
void write_image(const std::filesystem::path& path, const cv::Mat& image, ImageFormat format,
                 const EncodeOptions& options = {});

}  // namespace obscura
