#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace obscura::testing {

// A plain TCP connection to a loopback server, for requests no HTTP client would send
// (truncated bodies, bodies sent in pieces). Receiving gives up after 20 s, so a server that
// never answers fails the test instead of hanging it.
class RawConnection {
 public:
  explicit RawConnection(int port);
  ~RawConnection();
  RawConnection(const RawConnection&) = delete;
  RawConnection& operator=(const RawConnection&) = delete;

  bool connected() const { return connected_; }
  void send(std::string_view bytes);
  // Whether the server has sent something (or closed) yet.
  bool answered() const;
  // Everything until the server closes the connection.
  std::string receive_all();

 private:
  int socket_ = -1;
  bool connected_ = false;
};

// The status code of a raw HTTP response (0 when there is none).
int status_of(const std::string& response);

struct Part {
  std::string name, content, content_type;
};

std::string multipart_body(const std::vector<Part>& parts, const std::string& boundary);

// A POST /v1/localize request head claiming `content_length`, then `body`; `key` empty
// sends no Authorization header.
std::string localize_request(const std::string& body, const std::string& content_type, size_t content_length,
                             const std::string& key);

}  // namespace obscura::testing
