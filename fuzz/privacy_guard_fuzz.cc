// The privacy guard on whatever a query decodes to: each form's check either accepts or
// throws ServiceError.

#include <cstddef>
#include <cstdint>

#include "obscura/service/limits.h"
#include "obscura/service/privacy_guard.h"
#include "obscura/service/service_error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  obscura::RequestLimits limits;
  limits.max_pixels = 1'000'000;
  cv::Mat image;
  try {
    image = obscura::decode_query_image(std::string_view(reinterpret_cast<const char*>(data), size), limits);
  } catch (const obscura::ServiceError&) {
    return 0;
  }
  for (const obscura::QueryForm form : {obscura::QueryForm::kTwoValued, obscura::QueryForm::kPiecewiseConstant,
                                        obscura::QueryForm::kUnconstrained}) {
    try {
      obscura::check_query_in_scheme(image, form, "fuzz");
    } catch (const obscura::ServiceError&) {
    }
  }
  obscura::query_image_statistics(image);
  return 0;
}
