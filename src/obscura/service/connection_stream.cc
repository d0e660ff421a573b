#include "obscura/service/connection_stream.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>

#include <algorithm>
#include <cerrno>

#include <openssl/err.h>

namespace obscura {
namespace {

constexpr size_t kReceiveChunk = 16 << 10;

void address_of(const sockaddr_storage& address, std::string& ip, int& port) {
  char text[INET6_ADDRSTRLEN] = "";
  if (address.ss_family == AF_INET) {
    const auto& v4 = reinterpret_cast<const sockaddr_in&>(address);
    inet_ntop(AF_INET, &v4.sin_addr, text, sizeof(text));
    port = ntohs(v4.sin_port);
  } else if (address.ss_family == AF_INET6) {
    const auto& v6 = reinterpret_cast<const sockaddr_in6&>(address);
    inet_ntop(AF_INET6, &v6.sin6_addr, text, sizeof(text));
    port = ntohs(v6.sin6_port);
  }
  ip = text;
}

std::string openssl_error_text() {
  const unsigned long code = ERR_get_error();
  if (code == 0) return "connection closed during the handshake";
  char text[256];
  ERR_error_string_n(code, text, sizeof(text));
  return text;
}

}  // namespace

ConnectionStream::ConnectionStream(int socket, SSL* ssl, const ConnectionBudget& budget)
    : socket_(socket), ssl_(ssl), budget_(budget) {}

bool ConnectionStream::wait(bool for_write, Clock::time_point deadline) const {
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    if (left <= 0) return false;
    pollfd entry{socket_, static_cast<short>(for_write ? POLLOUT : POLLIN), 0};
    const int ready = ::poll(&entry, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (ready > 0) return true;
    if (ready < 0 && errno != EINTR) return false;
  }
}

bool ConnectionStream::accept_tls() {
  reading_started_ = true;
  read_deadline_ = Clock::now() + budget_.read_deadline;
  for (;;) {
    ERR_clear_error();
    const int result = SSL_accept(ssl_);
    if (result == 1) return true;
    const int error = SSL_get_error(ssl_, result);
    if (error != SSL_ERROR_WANT_READ && error != SSL_ERROR_WANT_WRITE) {
      tls_error_ = openssl_error_text();
      return false;
    }
    if (!wait(error == SSL_ERROR_WANT_WRITE, read_deadline_)) {
      refusal_ = ReadRefusal::kDeadline;
      tls_error_ = "the TLS handshake took too long";
      return false;
    }
  }
}

bool ConnectionStream::is_readable() const {
  if (buffer_offset_ < buffer_.size() || (ssl_ && SSL_pending(ssl_) > 0)) return true;
  return refusal_ == ReadRefusal::kNone && wait(false, reading_started_ ? read_deadline_ : Clock::now() + budget_.read_deadline);
}

bool ConnectionStream::is_writable() const {
  return wait(true, writing_started_ ? write_deadline_ : Clock::now() + budget_.write_deadline);
}

ssize_t ConnectionStream::receive(char* ptr, size_t size) {
  for (;;) {
    ssize_t n;
    bool want_write = false;
    if (ssl_) {
      ERR_clear_error();
      n = SSL_read(ssl_, ptr, static_cast<int>(std::min<size_t>(size, INT32_MAX)));
      if (n > 0) return n;
      const int error = SSL_get_error(ssl_, static_cast<int>(n));
      if (error == SSL_ERROR_ZERO_RETURN) return 0;
      if (error != SSL_ERROR_WANT_READ && error != SSL_ERROR_WANT_WRITE) return -1;
      want_write = error == SSL_ERROR_WANT_WRITE;
    } else {
      n = ::recv(socket_, ptr, size, 0);
      if (n >= 0) return n;
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) return -1;
    }
    if (!wait(want_write, read_deadline_)) {
      refusal_ = ReadRefusal::kDeadline;
      return -1;
    }
  }
}

bool ConnectionStream::measure(const char* data, size_t size) {
  size_t at = 0;
  while (!head_done_ && at < size) {
    const char c = data[at++];
    ++head_bytes_;
    if (c == '\n') {
      // An empty line (only CR) after the request line ends the head.
      if (line_bytes_ <= 1 && line_number_ > 0) head_done_ = true;
      ++line_number_;
      line_bytes_ = 0;
    } else {
      ++line_bytes_;
      const size_t line_limit = line_number_ == 0 ? budget_.max_request_line : budget_.max_header_line;
      if (line_bytes_ > line_limit + 1) {
        refusal_ = line_number_ == 0 ? ReadRefusal::kRequestLineTooLong : ReadRefusal::kHeaderLineTooLong;
        return false;
      }
    }
    if (head_bytes_ > budget_.max_head_bytes) {
      refusal_ = ReadRefusal::kHeadTooLarge;
      return false;
    }
  }
  body_bytes_ += size - at;
  if (body_bytes_ > budget_.max_body_bytes) {
    refusal_ = ReadRefusal::kBodyTooLarge;
    return false;
  }
  return true;
}

ssize_t ConnectionStream::read(char* ptr, size_t size) {
  if (buffer_offset_ == buffer_.size()) {
    if (refusal_ != ReadRefusal::kNone) return -1;
    if (!reading_started_) {
      reading_started_ = true;
      read_deadline_ = Clock::now() + budget_.read_deadline;
    }
    buffer_.resize(kReceiveChunk);
    const ssize_t n = receive(buffer_.data(), buffer_.size());
    buffer_.resize(n > 0 ? static_cast<size_t>(n) : 0);
    buffer_offset_ = 0;
    if (n <= 0) return n;
    if (!measure(buffer_.data(), buffer_.size())) {
      buffer_.clear();
      return -1;
    }
  }
  const size_t n = std::min(size, buffer_.size() - buffer_offset_);
  std::copy_n(buffer_.data() + buffer_offset_, n, ptr);
  buffer_offset_ += n;
  return static_cast<ssize_t>(n);
}

ssize_t ConnectionStream::write(const char* ptr, size_t size) {
  if (!writing_started_) {
    writing_started_ = true;
    write_deadline_ = Clock::now() + budget_.write_deadline;
  }
  for (;;) {
    ssize_t n;
    bool want_read = false;
    if (ssl_) {
      ERR_clear_error();
      n = SSL_write(ssl_, ptr, static_cast<int>(std::min<size_t>(size, INT32_MAX)));
      if (n > 0) {
        bytes_written_ += static_cast<size_t>(n);
        return n;
      }
      const int error = SSL_get_error(ssl_, static_cast<int>(n));
      if (error != SSL_ERROR_WANT_READ && error != SSL_ERROR_WANT_WRITE) return -1;
      want_read = error == SSL_ERROR_WANT_READ;
    } else {
      n = ::send(socket_, ptr, size, MSG_NOSIGNAL);
      if (n >= 0) {
        bytes_written_ += static_cast<size_t>(n);
        return n;
      }
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) return -1;
    }
    if (!wait(!want_read, write_deadline_)) return -1;
  }
}

void ConnectionStream::get_remote_ip_and_port(std::string& ip, int& port) const {
  sockaddr_storage address{};
  socklen_t length = sizeof(address);
  port = 0;
  ip.clear();
  if (::getpeername(socket_, reinterpret_cast<sockaddr*>(&address), &length) == 0) address_of(address, ip, port);
}

void ConnectionStream::get_local_ip_and_port(std::string& ip, int& port) const {
  sockaddr_storage address{};
  socklen_t length = sizeof(address);
  port = 0;
  ip.clear();
  if (::getsockname(socket_, reinterpret_cast<sockaddr*>(&address), &length) == 0) address_of(address, ip, port);
}

}  // namespace obscura
