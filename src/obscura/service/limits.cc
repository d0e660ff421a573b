#include "obscura/service/limits.h"

#include <charconv>

#include "obscura/service/service_error.h"

namespace obscura {

void RequestLimits::check() const {
  if (max_request_bytes == 0) fail("--max-request-bytes must be positive");
  if (max_pixels == 0) fail("--max-pixels must be positive");
  if (max_top_k < 1) fail("--max-top-k must be at least 1, got {}", max_top_k);
  if (max_jpeg_scans < 1) fail("--max-jpeg-scans must be at least 1, got {}", max_jpeg_scans);
  if (read_timeout_s < 1) fail("--read-timeout must be at least 1 s, got {}", read_timeout_s);
  if (write_timeout_s < 1) fail("--write-timeout must be at least 1 s, got {}", write_timeout_s);
}

DecodeOptions RequestLimits::decode_options() const {
  DecodeOptions options;
  options.max_pixels = max_pixels;
  options.allow_other_formats = false;
  options.max_jpeg_scans = max_jpeg_scans;
  return options;
}

void check_body_framing(const BodyFraming& framing, const RequestLimits& limits) {
  if (framing.content_encoding && !framing.content_encoding->empty() && *framing.content_encoding != "identity") {
    throw ServiceError(ServiceErrorType::kUnsupportedMediaType,
                       fmt::format("Content-Encoding \"{}\" is not accepted: send the body unencoded",
                                   framing.content_encoding->substr(0, 64)));
  }
  if (framing.transfer_encoding) {
    if (*framing.transfer_encoding != "chunked") {
      throw ServiceError(ServiceErrorType::kBadRequest,
                         fmt::format("Transfer-Encoding \"{}\": only chunked is accepted",
                                     framing.transfer_encoding->substr(0, 64)));
    }
    if (framing.content_length) {
      throw ServiceError(ServiceErrorType::kBadRequest, "Content-Length and Transfer-Encoding: chunked given together");
    }
    return;
  }
  if (!framing.content_length) {
    throw ServiceError(ServiceErrorType::kLengthRequired,
                       "the request has a body but neither Content-Length nor Transfer-Encoding: chunked");
  }
  const std::string& text = *framing.content_length;
  uint64_t length = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), length);
  if (text.empty() || text.front() < '0' || text.front() > '9' || error != std::errc() ||
      end != text.data() + text.size()) {
    throw ServiceError(ServiceErrorType::kBadRequest,
                       fmt::format("Content-Length \"{}\": expected a decimal byte count", text.substr(0, 64)));
  }
  if (length > limits.max_request_bytes) {
    throw ServiceError(ServiceErrorType::kPayloadTooLarge, fmt::format("request body of {} bytes is over the limit of {} bytes",
                                                                       length, limits.max_request_bytes));
  }
}

cv::Mat decode_query_image(std::string_view bytes, const RequestLimits& limits) {
  if (bytes.empty()) throw ServiceError(ServiceErrorType::kBadRequest, "the image part is empty");
  if (!has_image_signature(bytes)) {
    throw ServiceError(ServiceErrorType::kUnsupportedMediaType,
                       "the image part is not a JPEG, PNG, PBM or PBM+zstd image");
  }
  try {
    return decode_image(bytes, limits.decode_options(), "query image");
  } catch (const PixelLimitError& e) {
    throw ServiceError(ServiceErrorType::kPayloadTooLarge, e.what());
  } catch (const Error& e) {
    throw ServiceError(ServiceErrorType::kBadRequest, e.what());
  }
}

}  // namespace obscura
