#pragma once

#include <chrono>
#include <cstddef>
#include <string>

#include <httplib.h>
#include <openssl/ssl.h>

namespace obscura {

// What one connection may take from the server while its request arrives.
struct ConnectionBudget {
  // The whole request, head and body, must arrive within this from the first read; a
  // client trickling one byte a second is cut off all the same.
  std::chrono::milliseconds read_deadline{10'000};
  // The whole response must be taken within this from the first write.
  std::chrono::milliseconds write_deadline{10'000};
  size_t max_request_line = 8192;  // longer: 414
  size_t max_header_line = 8192;   // longer: 431
  size_t max_head_bytes = 64 << 10;  // request line and headers together; more: 431
  // Bytes after the head (body plus chunked and multipart framing); reads beyond fail.
  size_t max_body_bytes = 64u << 20;
};

// Why a connection's reads stopped before the request was complete.
enum class ReadRefusal { kNone, kDeadline, kRequestLineTooLong, kHeaderLineTooLong, kHeadTooLarge, kBodyTooLarge };

// cpp-httplib's view of one accepted connection, plain or TLS (after the handshake), on
// a non-blocking socket: every read and write waits only as long as the connection's
// deadlines leave, and the head is measured as it arrives, so that neither a slow
// sender nor an endless header line holds a worker or memory.
class ConnectionStream : public httplib::Stream {
 public:
  // `ssl` (may be null) is used, not owned.
  ConnectionStream(int socket, SSL* ssl, const ConnectionBudget& budget);

  // Runs the TLS handshake within the read deadline; false (with the reason set) when
  // it fails or takes too long.
  bool accept_tls();

  using httplib::Stream::write;
  bool is_readable() const override;
  bool is_writable() const override;
  ssize_t read(char* ptr, size_t size) override;
  ssize_t write(const char* ptr, size_t size) override;
  void get_remote_ip_and_port(std::string& ip, int& port) const override;
  void get_local_ip_and_port(std::string& ip, int& port) const override;
  ::socket_t socket() const override { return socket_; }

  ReadRefusal refusal() const { return refusal_; }
  size_t bytes_written() const { return bytes_written_; }
  const std::string& tls_error() const { return tls_error_; }

 private:
  using Clock = std::chrono::steady_clock;
  // Waits until the socket is readable (or writable) or `deadline` passes.
  bool wait(bool for_write, Clock::time_point deadline) const;
  ssize_t receive(char* ptr, size_t size);
  // Counts the head line by line; false (refusal set) when a limit is passed.
  bool measure(const char* data, size_t size);

  int socket_;
  SSL* ssl_;
  ConnectionBudget budget_;
  Clock::time_point read_deadline_{}, write_deadline_{};
  bool reading_started_ = false, writing_started_ = false;
  std::string buffer_;
  size_t buffer_offset_ = 0;
  // Head accounting: bytes of head, of the current line, the line number, and whether
  // the blank line that ends the head has arrived.
  size_t head_bytes_ = 0, line_bytes_ = 0, line_number_ = 0, body_bytes_ = 0;
  bool head_done_ = false;
  ReadRefusal refusal_ = ReadRefusal::kNone;
  size_t bytes_written_ = 0;
  std::string tls_error_;
};

}  // namespace obscura
