#include "obscura/service/service_error.h"

namespace obscura {

int http_status(ServiceErrorType type) {
  switch (type) {
    case ServiceErrorType::kBadRequest: return 400;
    case ServiceErrorType::kUnauthorized: return 401;
    case ServiceErrorType::kNotFound: return 404;
    case ServiceErrorType::kRequestTimeout: return 408;
    case ServiceErrorType::kLengthRequired: return 411;
    case ServiceErrorType::kPayloadTooLarge: return 413;
    case ServiceErrorType::kUriTooLong: return 414;
    case ServiceErrorType::kHeadersTooLarge: return 431;
    case ServiceErrorType::kUnsupportedMediaType: return 415;
    case ServiceErrorType::kNotInScheme: return 422;
    case ServiceErrorType::kOverloaded: return 503;
    case ServiceErrorType::kInternal: return 500;
  }
  return 500;
}

std::string_view error_type_name(ServiceErrorType type) {
  switch (type) {
    case ServiceErrorType::kBadRequest: return "bad_request";
    case ServiceErrorType::kUnauthorized: return "unauthorized";
    case ServiceErrorType::kNotFound: return "not_found";
    case ServiceErrorType::kRequestTimeout: return "request_timeout";
    case ServiceErrorType::kLengthRequired: return "length_required";
    case ServiceErrorType::kPayloadTooLarge: return "payload_too_large";
    case ServiceErrorType::kUriTooLong: return "uri_too_long";
    case ServiceErrorType::kHeadersTooLarge: return "headers_too_large";
    case ServiceErrorType::kUnsupportedMediaType: return "unsupported_media_type";
    case ServiceErrorType::kNotInScheme: return "not_in_scheme";
    case ServiceErrorType::kOverloaded: return "overloaded";
    case ServiceErrorType::kInternal: return "internal";
  }
  return "internal";
}

ServiceErrorType error_type_for_status(int status) {
  switch (status) {
    case 401: case 403: return ServiceErrorType::kUnauthorized;
    case 404: case 405: return ServiceErrorType::kNotFound;
    case 408: return ServiceErrorType::kRequestTimeout;
    case 411: return ServiceErrorType::kLengthRequired;
    case 413: return ServiceErrorType::kPayloadTooLarge;
    case 414: return ServiceErrorType::kUriTooLong;
    case 431: return ServiceErrorType::kHeadersTooLarge;
    case 415: return ServiceErrorType::kUnsupportedMediaType;
    case 422: return ServiceErrorType::kNotInScheme;
    case 503: return ServiceErrorType::kOverloaded;
    default: return status >= 400 && status < 500 ? ServiceErrorType::kBadRequest : ServiceErrorType::kInternal;
  }
}

nlohmann::json error_json(ServiceErrorType type, std::string_view message) {
  return {{"error", {{"type", error_type_name(type)}, {"status", http_status(type)}, {"message", message}}}};
}

}  // namespace obscura
