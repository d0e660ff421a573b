// Query image decoding with the server's limits (decode_query_image): any bytes either
// decode within max_pixels or throw ServiceError; never a crash, hang or huge allocation.

#include <cstddef>
#include <cstdint>

#include "obscura/service/limits.h"
#include "obscura/service/service_error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  obscura::RequestLimits limits;
  limits.max_pixels = 4'000'000;  // the server's default is 40 MP; smaller keeps runs fast
  try {
    const cv::Mat image = obscura::decode_query_image(
        std::string_view(reinterpret_cast<const char*>(data), size), limits);
    if (image.total() > limits.max_pixels) __builtin_trap();
  } catch (const obscura::ServiceError&) {
  }
  return 0;
}
