// Label maps stored in map files (decode_label_map) with a pixel cap.

#include <cstddef>
#include <cstdint>

#include "obscura/io/label_map_codec.h"
#include "obscura/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const cv::Mat labels =
        obscura::decode_label_map(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz", 4'000'000);
    if (labels.total() > 4'000'000) __builtin_trap();
  } catch (const obscura::Error&) {
  }
  return 0;
}
