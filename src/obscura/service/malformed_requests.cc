#include "obscura/service/malformed_requests.h"

#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <fmt/format.h>

#include "obscura/service/request_parsing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

constexpr std::string_view kHead = "POST /v1/localize HTTP/1.1\r\nHost: obscura\r\n";

std::string head(const std::string& api_key, const std::string& boundary) {
  std::string text(kHead);
  if (!api_key.empty()) text += "Authorization: Bearer " + api_key + "\r\n";
  return text + "Content-Type: multipart/form-data; boundary=" + boundary + "\r\n";
}

std::vector<MultipartPart> query_parts(const std::string& image, const std::string& query_text,
                                       const EncodedQuery& query) {
  std::vector<MultipartPart> parts = {{"image", image, "query", "application/octet-stream"},
                                      {"query", query_text, "", "application/json"}};
  if (query.global_descriptor) {
    parts.push_back({"global_descriptor", encode_global_descriptor(*query.global_descriptor), "",
                     "application/octet-stream"});
  }
  return parts;
}

std::string with_length(const std::string& head_text, const std::string& body, size_t length) {
  return head_text + fmt::format("Content-Length: {}\r\n\r\n", length) + body;
}

std::string chunked(const std::string& body) {
  std::string out;
  for (size_t at = 0; at < body.size(); at += 4096) {
    const std::string_view piece = std::string_view(body).substr(at, 4096);
    out += fmt::format("{:x}\r\n", piece.size());
    out += piece;
    out += "\r\n";
  }
  return out + "0\r\n\r\n";
}

}  // namespace

std::vector<RawRequest> malformed_requests(const EncodedQuery& query, const std::string& name, const Camera& camera,
                                           const std::string& photo, const MapInfo& map, const std::string& api_key) {
  const std::string query_text = query_json(name, camera, {}).dump();
  const std::vector<MultipartPart> parts = query_parts(query.image, query_text, query);
  const std::string boundary = multipart_boundary(parts);
  const std::string body = multipart_body(parts, boundary);
  const std::string head_text = head(api_key, boundary);
  std::vector<RawRequest> requests;
  requests.push_back({"truncated", with_length(head_text, body.substr(0, body.size() / 2), body.size() / 2), 400});
  if (map.query_form != "unconstrained") {
    const std::string photo_body = multipart_body(query_parts(photo, query_text, query), boundary);
    requests.push_back({"wrong-scheme", with_length(head_text, photo_body, photo_body.size()), 422});
  }
  if (map.max_request_bytes > 0) {
    requests.push_back(
        {"oversized", with_length(head_text, body.substr(0, 1024), map.max_request_bytes + 1), 413});
  }
  requests.push_back({"slow-sender", with_length(head_text, body, body.size()), 408, true});
  requests.push_back(
      {"compressed", head_text + fmt::format("Content-Encoding: gzip\r\nContent-Length: {}\r\n\r\n", body.size()) + body,
       415});
  requests.push_back({"no-length", head_text + "\r\n" + body, 411});
  const std::string bad_json = multipart_body(query_parts(query.image, "{\"camera\": [1,", query), boundary);
  requests.push_back({"bad-json", with_length(head_text, bad_json, bad_json.size()), 400});
  requests.push_back({"chunked", head_text + "Transfer-Encoding: chunked\r\n\r\n" + chunked(body), 200});
  return requests;
}

LoadSample send_raw_request(const std::string& url, const RawRequest& request, int timeout_s) {
  constexpr std::string_view kScheme = "http://";
  if (url.rfind(kScheme, 0) != 0) fail("--malformed needs an http:// server, not {}", url);
  const std::string authority = url.substr(kScheme.size(), url.find('/', kScheme.size()) - kScheme.size());
  const size_t colon = authority.rfind(':');
  const std::string host = colon == std::string::npos ? authority : authority.substr(0, colon);
  const std::string port = colon == std::string::npos ? "80" : authority.substr(colon + 1);
  addrinfo hints{};
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  if (getaddrinfo(host.c_str(), port.c_str(), &hints, &found) != 0 || !found) fail("{}: unknown host", url);
  const int s = ::socket(found->ai_family, found->ai_socktype, found->ai_protocol);
  const timeval limit{timeout_s, 0};
  ::setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &limit, sizeof(limit));
  ::setsockopt(s, SOL_SOCKET, SO_SNDTIMEO, &limit, sizeof(limit));
  const auto start = std::chrono::steady_clock::now();
  std::string response;
  if (::connect(s, found->ai_addr, found->ai_addrlen) == 0) {
    auto send_all = [&](std::string_view bytes) {
      while (!bytes.empty()) {
        const ssize_t n = ::send(s, bytes.data(), bytes.size(), MSG_NOSIGNAL);
        if (n <= 0) return;
        bytes.remove_prefix(static_cast<size_t>(n));
      }
    };
    const std::string_view bytes = request.bytes;
    if (request.trickle) {
      send_all(bytes.substr(0, bytes.size() / 2));
      const auto give_up = start + std::chrono::seconds(timeout_s);
      for (size_t at = bytes.size() / 2; at + 1 < bytes.size() && std::chrono::steady_clock::now() < give_up; ++at) {
        pollfd entry{s, POLLIN, 0};
        if (::poll(&entry, 1, 200) != 0) break;  // answered (or closed)
        send_all(bytes.substr(at, 1));
      }
    } else {
      send_all(bytes);
    }
    char buffer[16 << 10];
    for (ssize_t n; response.size() < (1u << 20) && (n = ::recv(s, buffer, sizeof(buffer), 0)) > 0;) {
      response.append(buffer, static_cast<size_t>(n));
    }
  }
  ::close(s);
  freeaddrinfo(found);
  LoadSample sample;
  sample.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (response.rfind("HTTP/1.", 0) == 0 && response.size() > 12) sample.status = std::atoi(response.c_str() + 9);
  return sample;
}

}  // namespace obscura
