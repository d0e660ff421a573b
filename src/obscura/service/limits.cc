#include "obscura/service/limits.h"

#include "obscura/service/service_error.h"

namespace obscura {

void RequestLimits::check() const {
  if (max_request_bytes == 0) fail("--max-request-bytes must be positive");
  if (max_pixels == 0) fail("--max-pixels must be positive");
  if (max_top_k < 1) fail("--max-top-k must be at least 1, got {}", max_top_k);
  if (read_timeout_s < 1) fail("--read-timeout must be at least 1 s, got {}", read_timeout_s);
  if (write_timeout_s < 1) fail("--write-timeout must be at least 1 s, got {}", write_timeout_s);
}

DecodeOptions RequestLimits::decode_options() const {
  DecodeOptions options;
  options.max_pixels = max_pixels;
  options.allow_other_formats = false;
  return options;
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
