#pragma once

#include <cstddef>
#include <string_view>

#include <opencv2/core.hpp>

#include "obscura/io/image_codec.h"

namespace obscura {

// What one request may cost the server. Sizes are checked before anything is decoded:
// the body length by the HTTP layer, the pixel count from the image header, so a small
// file claiming a huge image (a decompression bomb) is refused without allocating it.
struct RequestLimits {
  size_t max_request_bytes = 32u << 20;  // whole request body
  size_t max_pixels = 40'000'000;        // query image, from its header
  int max_top_k = 50;                    // references matched per request
  int read_timeout_s = 10;               // a client sending slower is cut off
  int write_timeout_s = 10;

  // Throws naming the field (as its serve option) when a limit is not positive.
  void check() const;
  // JPEG, PNG, PBM and PBM+zstd only: they read their size from the header first.
  DecodeOptions decode_options() const;
};

// Decodes an untrusted query image. Throws ServiceError: payload_too_large when its
// header claims more than max_pixels, unsupported_media_type when it is not JPEG, PNG,
// PBM or PBM+zstd, bad_request when it is corrupt or truncated.
cv::Mat decode_query_image(std::string_view bytes, const RequestLimits& limits);

}  // namespace obscura
