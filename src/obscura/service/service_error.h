#pragma once

#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

#include "obscura/util/error.h"

namespace obscura {

// The kinds of failure the localization service reports. Each has one HTTP status and a
// stable name that clients and the error metrics use.
enum class ServiceErrorType {
  kBadRequest,            // 400: malformed JSON, multipart or image, bad field
  kUnauthorized,          // 401: missing or wrong API key
  kNotFound,              // 404: no such endpoint
  kRequestTimeout,        // 408: the request head and body took longer than --read-timeout
  kLengthRequired,        // 411: a body with neither Content-Length nor chunked encoding
  kPayloadTooLarge,       // 413: request bytes or image pixels over the limits
  kUriTooLong,            // 414: a request line over the limit
  kHeadersTooLarge,       // 431: a header line, or the whole head, over the limit
  kUnsupportedMediaType,  // 415: not multipart/form-data, or the image is not JPEG/PNG/PBM
  kNotInScheme,           // 422: the query is not obfuscated with the map's scheme
  kOverloaded,            // 503: every worker busy and the queue full
  kInternal,              // 500
};

int http_status(ServiceErrorType type);
// "bad_request", "unauthorized", "not_found", "request_timeout", "length_required",
// "payload_too_large", "uri_too_long", "headers_too_large", "unsupported_media_type",
// "not_in_scheme", "overloaded", "internal".
std::string_view error_type_name(ServiceErrorType type);
// The type an HTTP error status stands for (for errors cpp-httplib answers itself, such
// as a truncated multipart body or an oversized request).
ServiceErrorType error_type_for_status(int status);

// A request the service refuses; the message is sent to the client, so it never names a
// server file.
class ServiceError : public Error {
 public:
  ServiceError(ServiceErrorType type, const std::string& message) : Error(message), type_(type) {}
  ServiceErrorType type() const { return type_; }

 private:
  ServiceErrorType type_;
};

// {"error": {"type": "...", "status": 4xx, "message": "..."}}
nlohmann::json error_json(ServiceErrorType type, std::string_view message);

}  // namespace obscura
