// The transport on its own, on loopback: TLS, shedding, and what the client reads.

// Before http_server.h: httplib.h includes <resolv.h>, whose `_res` macro breaks the
// Eigen headers client.h includes after it.
#include "obscura/service/client.h"
#include "obscura/service/http_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <thread>

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
#include "obscura/testing/tls_certificates.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {
using namespace std::chrono_literals;

// A GuardedHttpServer with a few routes, serving on a free loopback port.
class TestServer {
 public:
  TestServer(int workers, size_t queue, std::shared_ptr<SSL_CTX> tls = nullptr)
      : http_(workers, queue, ConnectionBudget{}, std::move(tls)) {
    http_.set_overload_answer(R"({"error":{"type":"overloaded"}})");
    http_.Get("/healthz", [](const httplib::Request&, httplib::Response& res) { res.set_content("ok\n", "text/plain"); });
    http_.Get("/slow", [](const httplib::Request&, httplib::Response& res) {
      std::this_thread::sleep_for(300ms);
      res.set_content("done\n", "text/plain");
    });
    http_.Get("/big", [](const httplib::Request&, httplib::Response& res) {
      res.set_content(std::string(3 << 20, 'x'), "application/octet-stream");
    });
    port_ = http_.bind("127.0.0.1", 0);
    thread_ = std::thread([this] { http_.listen_after_bind(); });
    while (!http_.is_running()) std::this_thread::sleep_for(5ms);
  }
  ~TestServer() {
    http_.stop();
    thread_.join();
  }
  int port() const { return port_; }

 private:
  GuardedHttpServer http_;
  int port_ = 0;
  std::thread thread_;
};

// The status of one GET over a raw socket (0: no answer within 10 s).
int raw_get_status(int port, const std::string& path) {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  const timeval limit{10, 0};
  ::setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &limit, sizeof(limit));
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(static_cast<uint16_t>(port));
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  std::string response;
  if (::connect(s, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0) {
    const std::string request = "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n";
    ::send(s, request.data(), request.size(), MSG_NOSIGNAL);
    char buffer[4096];
    for (ssize_t n; (n = ::recv(s, buffer, sizeof(buffer), 0)) > 0;) response.append(buffer, n);
  }
  ::close(s);
  return response.size() > 12 ? std::stoi(response.substr(9, 3)) : 0;
}

TEST(GuardedHttpServer, ConnectionFloodBeyondTheQueueIsAnswered503NeverLeftHanging) {
  TestServer server(1, 2);
  constexpr int kConnections = 40;
  std::vector<int> statuses(kConnections);
  std::vector<std::thread> clients;
  for (int i = 0; i < kConnections; ++i) {
    clients.emplace_back([&, i] { statuses[i] = raw_get_status(server.port(), "/slow"); });
  }
  for (std::thread& client : clients) client.join();
  int ok = 0, shed = 0;
  for (const int status : statuses) {
    EXPECT_TRUE(status == 200 || status == 503) << status;
    ok += status == 200;
    shed += status == 503;
  }
  EXPECT_GE(ok, 1);
  EXPECT_GE(shed, kConnections - 3 * 4) << "1 worker + 2 waiting, each 300 ms, while the flood arrives";
  EXPECT_EQ(raw_get_status(server.port(), "/healthz"), 200);
}

// Issue 18, defect 6: the client read whatever a server sent.
TEST(ServiceClient, AnswerOverTheLimitIsAnErrorNotAMemoryHog) {
  TestServer server(2, 2);
  ClientOptions options;
  options.max_response_bytes = 1 << 20;
  ServiceClient client("http://127.0.0.1:" + std::to_string(server.port()), options);
  try {
    client.get("/big");
    ADD_FAILURE() << "read a 3 MiB answer with a 1 MiB limit";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--max-response-bytes"), std::string::npos) << e.what();
  }
  EXPECT_EQ(client.get("/healthz").raw_body, "ok\n");
}

TEST(GuardedHttpServer, HttpsWithTheServersCaIsVerifiedAndAnyOtherCertificateIsRefused) {
  const std::filesystem::path dir = testing::temp_dir("https");
  const testing::TlsFiles files = testing::make_self_signed_certificate(dir / "server", "127.0.0.1");
  const testing::TlsFiles other = testing::make_self_signed_certificate(dir / "other", "127.0.0.1");
  TestServer server(2, 2, make_tls_server_context(files.certificate, files.key));
  const std::string url = "https://127.0.0.1:" + std::to_string(server.port());

  ClientOptions trusted;
  trusted.ca_file = files.certificate;
  ServiceClient client(url, trusted);
  const ServiceReply reply = client.get("/healthz");
  EXPECT_EQ(reply.status, 200);
  EXPECT_EQ(reply.raw_body, "ok\n");

  for (const std::filesystem::path& ca : {std::filesystem::path(), other.certificate}) {
    ClientOptions options;
    options.ca_file = ca;
    ServiceClient untrusting(url, options);
    try {
      untrusting.get("/healthz");
      ADD_FAILURE() << "accepted a certificate not signed by " << (ca.empty() ? "a system CA" : ca.string());
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("not trusted"), std::string::npos) << e.what();
    }
  }
  // Plain HTTP to the TLS port gets no answer rather than a hang.
  ClientOptions quick;
  quick.timeout_s = 2;
  ServiceClient plain("http://127.0.0.1:" + std::to_string(server.port()), quick);
  EXPECT_THROW(plain.get("/healthz"), Error);
  EXPECT_EQ(client.get("/healthz").status, 200);

  EXPECT_THROW(make_tls_server_context(dir / "missing.pem", files.key), Error);
  EXPECT_THROW(make_tls_server_context(files.certificate, other.key), Error);
}

}  // namespace
}  // namespace obscura
