#include "obscura/service/service_error.h"

#include <gtest/gtest.h>

namespace obscura {
namespace {

TEST(ServiceError, EveryTypeHasItsStatusAndNameAndRoundTripsThroughTheStatus) {
  for (const ServiceErrorType type :
       {ServiceErrorType::kBadRequest, ServiceErrorType::kUnauthorized, ServiceErrorType::kNotFound,
        ServiceErrorType::kRequestTimeout, ServiceErrorType::kLengthRequired, ServiceErrorType::kPayloadTooLarge,
        ServiceErrorType::kUriTooLong, ServiceErrorType::kHeadersTooLarge, ServiceErrorType::kUnsupportedMediaType,
        ServiceErrorType::kNotInScheme, ServiceErrorType::kOverloaded, ServiceErrorType::kInternal}) {
    EXPECT_EQ(error_type_for_status(http_status(type)), type) << error_type_name(type);
  }
  EXPECT_EQ(http_status(ServiceErrorType::kNotInScheme), 422);
  // Not folded into 413: a long URL and a long header are not oversized bodies.
  EXPECT_EQ(http_status(error_type_for_status(414)), 414);
  EXPECT_EQ(http_status(error_type_for_status(431)), 431);
  EXPECT_EQ(error_type_for_status(418), ServiceErrorType::kBadRequest);
  EXPECT_EQ(error_type_for_status(502), ServiceErrorType::kInternal);
}

TEST(ServiceError, JsonCarriesTypeStatusAndMessage) {
  const nlohmann::json json = error_json(ServiceErrorType::kPayloadTooLarge, "too big");
  EXPECT_EQ(json["error"]["type"], "payload_too_large");
  EXPECT_EQ(json["error"]["status"], 413);
  EXPECT_EQ(json["error"]["message"], "too big");
}

}  // namespace
}  // namespace obscura
