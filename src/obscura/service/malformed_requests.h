#pragma once

#include <chrono>
#include <string>
#include <vector>

#include "obscura/service/client.h"
#include "obscura/service/load_generator.h"

namespace obscura {

// One hand-made POST /v1/localize and the status a correct server answers it with.
// Sent over a raw socket at once, or, with `trickle`, half of it and then a byte every
// 200 ms (never the whole) until an answer comes.
struct RawRequest {
  std::string kind;
  std::string bytes;
  int expected_status = 200;
  bool trickle = false;
};

// What a hostile or broken client sends, built around one valid query (`query` encoded
// for the server's map, `photo` the original photo's file bytes):
//   truncated     the body cut in half, Content-Length saying so            400
//   wrong-scheme  the original photo instead of the obfuscated image        422 (or 415
//                 when the map is unconstrained and the photo is accepted:  not built)
//   oversized     Content-Length over the server's max_request_bytes        413
//   slow-sender   half the request, then a byte every 200 ms                 408
//   compressed    Content-Encoding: gzip                                     415
//   no-length     a body with neither Content-Length nor chunked             411
//   bad-json      a query part that is not JSON                              400
//   chunked       the valid query, chunked                                   200
std::vector<RawRequest> malformed_requests(const EncodedQuery& query, const std::string& name, const Camera& camera,
                                           const std::string& photo, const MapInfo& map, const std::string& api_key);

// Sends `request` to an http://HOST:PORT server and reads the answer to the end.
// Status 0 when no answer came within `timeout_s`.
LoadSample send_raw_request(const std::string& url, const RawRequest& request, int timeout_s);

}  // namespace obscura
