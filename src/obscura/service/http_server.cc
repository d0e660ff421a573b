#include "obscura/service/http_server.h"

#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <fmt/format.h>
#include <openssl/err.h>

#include "obscura/service/service_error.h"
#include "obscura/service/work_queue.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

constexpr int kListenBacklog = 1024;
constexpr auto kLinger = std::chrono::milliseconds(2000);
constexpr size_t kMaxLingering = 4096;

// Set while the accepting thread runs a connection no worker could take.
thread_local bool t_shedding = false;
thread_local const ConnectionStream* t_connection = nullptr;

// Connections beyond the workers and the queue are run by the accepting thread with
// t_shedding set, which answers them 503 without reading them.
class SheddingTaskQueue : public httplib::TaskQueue {
 public:
  SheddingTaskQueue(int workers, size_t capacity) : work_(workers, capacity) {}

  void enqueue(std::function<void()> fn) override {
    if (work_.try_push(fn)) return;
    t_shedding = true;
    fn();
    t_shedding = false;
  }
  void shutdown() override { work_.shutdown(); }

 private:
  BoundedWorkQueue work_;
};

std::string_view reason_phrase(int status) {
  switch (status) {
    case 400: return "Bad Request";
    case 408: return "Request Timeout";
    case 413: return "Payload Too Large";
    case 414: return "URI Too Long";
    case 431: return "Request Header Fields Too Large";
    case 503: return "Service Unavailable";
    default: return "Error";
  }
}

void send_all_now(int socket, const std::string& bytes) {
  size_t sent = 0;
  while (sent < bytes.size()) {
    const ssize_t n = ::send(socket, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n <= 0) return;
    sent += static_cast<size_t>(n);
  }
}

std::string tls_error_text() {
  char text[256] = "unknown error";
  if (const unsigned long code = ERR_get_error()) ERR_error_string_n(code, text, sizeof(text));
  return text;
}

}  // namespace

std::string json_http_response(int status, const std::string& json) {
  return fmt::format(
      "HTTP/1.1 {} {}\r\nContent-Type: application/json\r\nContent-Length: {}\r\nConnection: close\r\n\r\n{}", status,
      reason_phrase(status), json.size(), json);
}

std::shared_ptr<SSL_CTX> make_tls_server_context(const std::filesystem::path& certificate,
                                                 const std::filesystem::path& private_key) {
  std::shared_ptr<SSL_CTX> context(SSL_CTX_new(TLS_server_method()), SSL_CTX_free);
  if (!context) fail("cannot create a TLS context: {}", tls_error_text());
  SSL_CTX_set_min_proto_version(context.get(), TLS1_2_VERSION);
  if (SSL_CTX_use_certificate_chain_file(context.get(), certificate.c_str()) != 1) {
    fail("--tls-cert {}: not a readable PEM certificate ({})", certificate.string(), tls_error_text());
  }
  if (SSL_CTX_use_PrivateKey_file(context.get(), private_key.c_str(), SSL_FILETYPE_PEM) != 1) {
    fail("--tls-key {}: not a readable PEM private key ({})", private_key.string(), tls_error_text());
  }
  if (SSL_CTX_check_private_key(context.get()) != 1) {
    fail("--tls-key {}: does not match the certificate {}", private_key.string(), certificate.string());
  }
  return context;
}

GuardedHttpServer::GuardedHttpServer(int workers, size_t queue_capacity, const ConnectionBudget& budget,
                                     std::shared_ptr<SSL_CTX> tls)
    : budget_(budget), tls_(std::move(tls)), closer_(kLinger, kMaxLingering) {
  new_task_queue = [workers, queue_capacity] { return new SheddingTaskQueue(workers, queue_capacity); };
  // SO_REUSEADDR only (httplib's default adds SO_REUSEPORT, which lets a second server
  // bind the same port and take half of its connections).
  set_socket_options([](::socket_t socket) {
    const int yes = 1;
    ::setsockopt(socket, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  set_keep_alive_max_count(1);
  set_payload_max_length(budget.max_body_bytes);
}

GuardedHttpServer::~GuardedHttpServer() = default;

int GuardedHttpServer::bind(const std::string& host, int port) {
  errno = 0;
  int bound = port;
  if (port == 0) {
    bound = bind_to_any_port(host);
  } else if (!bind_to_port(host, port)) {
    bound = -1;
  }
  if (bound < 0) {
    if (errno == EADDRINUSE) fail("cannot listen on {}:{}: port in use", host, port);
    fail("cannot listen on {}:{} ({})", host, port, errno ? std::strerror(errno) : "not an address of this machine");
  }
  // httplib listens with a backlog of 5; a burst of connections would wait for SYN
  // retries instead of being answered (or shed) at once.
  ::listen(svr_sock_, kListenBacklog);
  return bound;
}

void GuardedHttpServer::set_overload_answer(std::string json) { overload_answer_ = std::move(json); }

const ConnectionStream* GuardedHttpServer::current_connection() { return t_connection; }

void GuardedHttpServer::shed(int socket) {
  if (!tls_) send_all_now(socket, json_http_response(503, overload_answer_));
  closer_.close(socket);
}

bool GuardedHttpServer::process_and_close_socket(::socket_t sock) {
  ::fcntl(sock, F_SETFL, ::fcntl(sock, F_GETFL) | O_NONBLOCK);
  if (t_shedding) {
    shed(sock);
    return true;
  }
  std::unique_ptr<SSL, decltype(&SSL_free)> ssl(tls_ ? SSL_new(tls_.get()) : nullptr, SSL_free);
  if (ssl) SSL_set_fd(ssl.get(), sock);
  ConnectionStream stream(sock, ssl.get(), budget_);
  bool answered = false;
  if (!ssl || stream.accept_tls()) {
    t_connection = &stream;
    bool connection_closed = false;
    answered = process_request(stream, /*close_connection=*/true, connection_closed, nullptr);
    t_connection = nullptr;
    // httplib answers nothing when the request line never arrived whole.
    if (stream.bytes_written() == 0) {
      int status = 0;
      std::string message;
      switch (stream.refusal()) {
        case ReadRefusal::kDeadline:
          status = 408;
          message = fmt::format("the request did not arrive within {} s", budget_.read_deadline.count() / 1000.0);
          break;
        case ReadRefusal::kRequestLineTooLong:
          status = 414;
          message = fmt::format("the request line is over {} bytes", budget_.max_request_line);
          break;
        case ReadRefusal::kHeaderLineTooLong:
        case ReadRefusal::kHeadTooLarge:
          status = 431;
          message = fmt::format("the request head is over {} bytes", budget_.max_head_bytes);
          break;
        case ReadRefusal::kBodyTooLarge:
        case ReadRefusal::kNone: break;
      }
      if (status != 0) stream.write(json_http_response(status, error_json(error_type_for_status(status), message).dump()));
    }
    if (ssl) SSL_shutdown(ssl.get());
  }
  ssl.reset();
  closer_.close(sock);
  return answered;
}

}  // namespace obscura
