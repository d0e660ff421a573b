// POST /v1/localize after multipart splitting: the query JSON (camera, name, options) and
// the global descriptor are parsed with range checks; bad input is ServiceError only.

#include <cstddef>
#include <cstdint>

#include "fuzz_input.h"
#include "obscura/service/request_parsing.h"
#include "obscura/service/service_error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // query JSON, then the global descriptor bytes, then the image bytes.
  const std::vector<std::string> fields = obscura::fuzz::split_fields(data, size, 3);
  obscura::RequestParts parts;
  parts["query"] = {fields[0], "application/json", ""};
  if (!fields[1].empty()) parts["global_descriptor"] = {fields[1], "application/octet-stream", ""};
  parts["image"] = {fields[2], "image/png", "query.png"};
  try {
    const obscura::LocalizeRequest request =
        obscura::parse_localize_request(parts, obscura::LocalizeOptions{}, obscura::RequestLimits{});
    if (request.camera.width <= 0 || request.camera.height <= 0) __builtin_trap();
  } catch (const obscura::ServiceError&) {
  }
  return 0;
}
