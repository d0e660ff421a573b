#pragma once

#include <cstddef>
#include <optional>
#include <string>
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
  int max_jpeg_scans = 64;               // progressive scans of a JPEG query (each a pass over it)
  // The whole request, head and body, must arrive within this; the whole answer must be
  // taken within write_timeout_s. A client trickling bytes is cut off all the same.
  int read_timeout_s = 10;
  int write_timeout_s = 10;

  // Throws naming the field (as its serve option) when a limit is not positive.
  void check() const;
  // JPEG, PNG, PBM and PBM+zstd only: they read their size from the header first.
  DecodeOptions decode_options() const;
};

// How a request's head says its body comes.
struct BodyFraming {
  std::optional<std::string> content_length, transfer_encoding, content_encoding;
};

// Throws ServiceError before any of the body is read: unsupported_media_type for any
// Content-Encoding but identity (an inflated body could exceed every limit),
// bad_request for a Content-Length that is not a decimal count or comes with chunked
// encoding, or a transfer coding other than chunked; length_required when neither says
// where the body ends (it would be read until the client closes); payload_too_large
// when Content-Length is over max_request_bytes. Chunked bodies are counted as they
// arrive.
void check_body_framing(const BodyFraming& framing, const RequestLimits& limits);

// Decodes an untrusted query image. Throws ServiceError: payload_too_large when its
// header claims more than max_pixels, unsupported_media_type when it is not JPEG, PNG,
// PBM or PBM+zstd, bad_request when it is corrupt or truncated.
cv::Mat decode_query_image(std::string_view bytes, const RequestLimits& limits);

}  // namespace obscura
