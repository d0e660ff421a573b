#include "obscura/io/image_codec.h"

#include <cstdio>
#include <cstring>
#include <memory>
#include <vector>

#include <zstd.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "obscura/io/image_format_codecs.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {

namespace codec_detail {

void check_pixel_count(size_t width, size_t height, const DecodeOptions& options,
                       std::string_view name, std::string_view what) {
  if (width == 0 || height == 0) fail("{}: {} header gives an empty image ({}x{})", name, what, width, height);
  // Division, not multiplication: a forged header must not overflow the check.
  if (width > options.max_pixels / height || width > static_cast<size_t>(INT32_MAX) ||
      height > static_cast<size_t>(INT32_MAX)) {
    throw PixelLimitError(fmt::format("{}: {} header claims {}x{} pixels, more than the limit of {} pixels", name,
                                      what, width, height, options.max_pixels));
  }
}

}  // namespace codec_detail

namespace {

using namespace codec_detail;

constexpr unsigned char kZstdMagic[4] = {0x28, 0xB5, 0x2F, 0xFD};

bool starts_with(std::string_view bytes, const void* prefix, size_t size) {
  return bytes.size() >= size && std::memcmp(bytes.data(), prefix, size) == 0;
}

bool is_jpeg(std::string_view bytes) {
  const unsigned char soi[3] = {0xFF, 0xD8, 0xFF};
  return starts_with(bytes, soi, 3);
}
bool is_png(std::string_view bytes) {
  const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  return starts_with(bytes, signature, 8);
}
bool is_pbm(std::string_view bytes) { return starts_with(bytes, "P4", 2); }
bool is_zstd(std::string_view bytes) { return starts_with(bytes, kZstdMagic, 4); }

// ---------------------------------------------------------------- other formats (OpenCV)

cv::Mat decode_with_opencv(std::string_view bytes, const DecodeOptions& options, std::string_view name) {
  const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                       const_cast<char*>(bytes.data()));
  cv::Mat image;
  try {
    image = cv::imdecode(buffer, cv::IMREAD_UNCHANGED | cv::IMREAD_IGNORE_ORIENTATION);
  } catch (const cv::Exception& e) {
    fail("{}: cannot decode image ({})", name, e.err);
  }
  if (image.empty()) fail("{}: not an image in a format Obscura reads (or a corrupt one)", name);
  check_pixel_count(image.cols, image.rows, options, name, "image");
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2BGR);
  if (image.channels() == 2 || image.channels() > 4) {
    fail("{}: unsupported channel count {}", name, image.channels());
  }
  const bool keep = options.keep_16bit && image.depth() == CV_16U && image.channels() == 1;
  if (image.depth() != CV_8U && !keep) {
    if (image.depth() == CV_16U) {
      image.convertTo(image, CV_8U, 1.0 / 257.0);
    } else if (image.depth() == CV_8S) {
      fail("{}: signed 8-bit images are not supported", name);
    } else {
      fail("{}: {}-bit samples are not supported here (expected 8 or 16-bit)", name,
           image.elemSize1() * 8);
    }
  }
  return image;
}

}  // namespace

ImageFormat parse_image_format(std::string_view name) {
  if (name == "jpg" || name == "jpeg") return ImageFormat::jpg;
  if (name == "png") return ImageFormat::png;
  if (name == "bilevel-png") return ImageFormat::bilevel_png;
  if (name == "pbm-zst") return ImageFormat::pbm_zst;
  fail("image format '{}': expected jpg, png, bilevel-png or pbm-zst", name);
}

std::string_view image_format_name(ImageFormat format) {
  switch (format) {
    case ImageFormat::jpg: return "jpg";
    case ImageFormat::png: return "png";
    case ImageFormat::bilevel_png: return "bilevel-png";
    case ImageFormat::pbm_zst: return "pbm-zst";
  }
  return "";
}

bool is_lossless(ImageFormat format) { return format != ImageFormat::jpg; }

std::string_view image_format_extension(ImageFormat format) {
  switch (format) {
    case ImageFormat::jpg: return ".jpg";
    case ImageFormat::png:
    case ImageFormat::bilevel_png: return ".png";
    case ImageFormat::pbm_zst: return ".pbm.zst";
  }
  return "";
}

void EncodeOptions::check() const {
  if (jpeg_quality < 1 || jpeg_quality > 100) fail("jpeg quality {}: expected 1..100", jpeg_quality);
  if (png_compression < 0 || png_compression > 9) fail("png compression {}: expected 0..9", png_compression);
  if (bilevel_compression < 0 || bilevel_compression > 9) {
    fail("bilevel png compression {}: expected 0..9", bilevel_compression);
  }
  if (zstd_level < 1 || zstd_level > ZSTD_maxCLevel()) {
    fail("zstd level {}: expected 1..{}", zstd_level, ZSTD_maxCLevel());
  }
}

void DecodeOptions::check() const {
  if (max_pixels == 0) fail("max_pixels must be positive");
  if (max_jpeg_scans < 0) fail("max_jpeg_scans {}: expected 0 (no limit) or more", max_jpeg_scans);
}

bool is_two_valued(const cv::Mat& image) {
  if (image.empty() || image.type() != CV_8UC1) return false;
  for (int y = 0; y < image.rows; ++y) {
    const unsigned char* row = image.ptr<unsigned char>(y);
    for (int x = 0; x < image.cols; ++x) {
      if (row[x] != 0 && row[x] != 255) return false;
    }
  }
  return true;
}

std::string encode_image(const cv::Mat& image, ImageFormat format, const EncodeOptions& options) {
  options.check();
  if (image.empty()) fail("cannot encode an empty image");
  const bool bilevel = format == ImageFormat::bilevel_png || format == ImageFormat::pbm_zst;
  if (bilevel && !is_two_valued(image)) {
    fail("format {} needs a two-valued image (one channel, every pixel 0 or 255); this "
         "method's output has other values: use jpg or png",
         image_format_name(format));
  }
  const int type = image.type();
  if (type != CV_8UC1 && type != CV_8UC3 && !(format == ImageFormat::png && type == CV_16UC1)) {
    fail("cannot encode image of OpenCV type {} as {} (expected 8-bit grey or BGR{})", type,
         image_format_name(format), format == ImageFormat::png ? ", or 16-bit grey" : "");
  }
  switch (format) {
    case ImageFormat::jpg: {
      std::vector<unsigned char> buffer;
      if (!cv::imencode(".jpg", image, buffer, {cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality})) {
        fail("JPEG encoding failed");
      }
      return std::string(buffer.begin(), buffer.end());
    }
    case ImageFormat::png: return encode_png(image, false, options.png_compression);
    case ImageFormat::bilevel_png: return encode_png(image, true, options.bilevel_compression);
    case ImageFormat::pbm_zst: return encode_pbm_zst(image, options.zstd_level);
  }
  fail("unknown image format");
}

bool has_jpeg_signature(std::string_view bytes) { return is_jpeg(bytes); }

bool has_image_signature(std::string_view bytes) {
  return is_jpeg(bytes) || is_png(bytes) || is_zstd(bytes) || is_pbm(bytes);
}

cv::Mat decode_image(std::string_view bytes, const DecodeOptions& options, std::string_view name) {
  options.check();
  if (bytes.empty()) fail("{}: empty file (zero bytes)", name);
  if (is_jpeg(bytes)) return decode_jpeg(bytes, options, name);
  if (is_png(bytes)) return decode_png(bytes, options, name);
  if (is_zstd(bytes)) return decode_pbm_zst(bytes, options, name);
  if (is_pbm(bytes)) return decode_pbm(bytes, options, name);
  if (!options.allow_other_formats) {
    fail("{}: not a JPEG, PNG, PBM or PBM+zstd image", name);
  }
  return decode_with_opencv(bytes, options, name);
}

cv::Mat read_image(const std::filesystem::path& path, const DecodeOptions& options) {
  if (std::filesystem::is_directory(path)) fail("{}: is a folder, not an image", path.string());
  const std::string bytes = read_file(path);
  return decode_image(bytes, options, path.string());
}

void write_image(const std::filesystem::path& path, const cv::Mat& image, ImageFormat format,
                 const EncodeOptions& options) {
  write_file_atomic(path, encode_image(image, format, options));
}

}  // namespace obscura
