#pragma once

// The per-format codecs behind image_codec.h (decode_image / encode_image dispatch to them).

#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "obscura/io/image_codec.h"

namespace obscura::codec_detail {

// Refuses an empty image or one of more pixels than options.max_pixels (PixelLimitError),
// from the header's dimensions, before anything is allocated.
void check_pixel_count(size_t width, size_t height, const DecodeOptions& options, std::string_view name,
                       std::string_view what);

cv::Mat decode_jpeg(std::string_view bytes, const DecodeOptions& options, std::string_view name);

cv::Mat decode_png(std::string_view bytes, const DecodeOptions& options, std::string_view name);
std::string encode_png(const cv::Mat& image, bool bilevel, int compression);

cv::Mat decode_pbm(std::string_view bytes, const DecodeOptions& options, std::string_view name);
cv::Mat decode_pbm_zst(std::string_view bytes, const DecodeOptions& options, std::string_view name);
std::string encode_pbm_zst(const cv::Mat& image, int level);

}  // namespace obscura::codec_detail
