#pragma once

// The service tests' fixture: a server on a free loopback port with the small fountain-P11
// map (canny), and helpers for requests no HTTP client would send. Test-only; each test
// file includes it once (everything here has internal linkage).

#include "obscura/service/server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>
#include <zlib.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "obscura/io/image_codec.h"
#include "obscura/localization/localization_json.h"
#include "obscura/service/client.h"
#include "obscura/testing/loopback_http.h"
#include "obscura/testing/small_maps.h"
#include "obscura/testing/testing.h"
#include "obscura/testing/tls_certificates.h"
#include "obscura/util/atomic_file.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kApiKey = "test-key-0123456789abcdef";

using testing::multipart_body;
using testing::Part;
using testing::RawConnection;
using testing::status_of;

inline std::string post_request(const std::string& body, const std::string& content_type, size_t content_length,
                         const std::string& key = kApiKey) {
  return testing::localize_request(body, content_type, content_length, key);
}

// A bilevel PNG whose header claims 20000x20000 pixels (valid CRC): a decompression bomb.
inline std::string png_claiming_20000_squared() {
  cv::Mat small(16, 16, CV_8UC1, cv::Scalar(255));
  std::string png = encode_image(small, ImageFormat::bilevel_png);
  for (const int offset : {16, 20}) {
    for (int k = 0; k < 4; ++k) png[offset + k] = static_cast<char>(20000u >> (24 - 8 * k));
  }
  const uint32_t crc = crc32(0, reinterpret_cast<const Bytef*>(png.data() + 12), 17);
  for (int k = 0; k < 4; ++k) png[29 + k] = static_cast<char>(crc >> (24 - 8 * k));
  return png;
}

inline bool same_pose(const nlohmann::json& a, const nlohmann::json& b) { return a["qvec"] == b["qvec"] && a["tvec"] == b["tvec"]; }

// A server of its own, for tests that change the limits or fill the workers.
class RunningServer {
 public:
  RunningServer(const fs::path& map, const ServerOptions& options)
      : server_(map, {testing::shared_models_dir(), std::nullopt}, options), port_(server_.bind()) {
    thread_ = std::thread([this] { server_.serve(); });
  }
  ~RunningServer() {
    server_.stop();
    thread_.join();
  }
  int port() const { return port_; }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }

 private:
  LocalizationServer server_;
  int port_;
  std::thread thread_;
};

inline ServerOptions small_server_options() {
  ServerOptions options;
  options.port = 0;
  options.threads = 1;
  options.queue_capacity = 1;
  options.limits.read_timeout_s = 1;
  options.limits.max_request_bytes = 1 << 20;
  return options;
}

inline std::string gzip(const std::string& bytes) {
  z_stream stream{};
  deflateInit2(&stream, 9, Z_DEFLATED, 16 + MAX_WBITS, 8, Z_DEFAULT_STRATEGY);
  std::string out(deflateBound(&stream, bytes.size()), '\0');
  stream.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(bytes.data()));
  stream.avail_in = static_cast<uInt>(bytes.size());
  stream.next_out = reinterpret_cast<Bytef*>(out.data());
  stream.avail_out = static_cast<uInt>(out.size());
  deflate(&stream, Z_FINISH);
  out.resize(stream.total_out);
  deflateEnd(&stream);
  return out;
}

inline std::string error_type_of(const std::string& response) {
  const size_t body = response.find("\r\n\r\n");
  if (body == std::string::npos) return "";
  const nlohmann::json json = nlohmann::json::parse(response.substr(body + 4), nullptr, false);
  return json.is_object() && json.contains("error") ? json["error"].value("type", "") : "";
}

inline std::string round_trip(int port, const std::string& request) {
  RawConnection connection(port);
  EXPECT_TRUE(connection.connected());
  connection.send(request);
  return connection.receive_all();
}

class ServerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (testing::shared_data_dir().empty() || testing::shared_models_dir().empty()) return;
    map_ = testing::small_fountain().map("canny");
    ServerOptions options;
    options.port = 0;
    options.threads = 2;
    options.queue_capacity = 8;
    options.api_key = kApiKey;
    options.limits.read_timeout_s = 3;
    server_ = new LocalizationServer(map_, {testing::shared_models_dir(), std::nullopt}, options);
    port_ = server_->bind();
    thread_ = new std::thread([] { server_->serve(); });
  }
  static void TearDownTestSuite() {
    if (!server_) return;
    server_->stop();
    thread_->join();
    delete thread_;
    delete server_;
    server_ = nullptr;
  }

  void SetUp() override {
    OBSCURA_REQUIRE_DATA();
    OBSCURA_REQUIRE_MODELS();
  }

  static std::string url() { return "http://127.0.0.1:" + std::to_string(port_); }
  static ServiceClient client(const std::string& key = kApiKey) {
    ClientOptions options;
    options.api_key = key;
    return ServiceClient(url(), options);
  }
  const testing::SmallFountain& scene() const { return testing::small_fountain(); }

  // What `obscura client localize` sends for one photo.
  EncodedQuery encoded(const std::string& name) const {
    ServiceClient c = client();
    return query_encoder_for(c, testing::shared_models_dir()).encode(read_image(scene().image(name)), name, 0);
  }

  inline static fs::path map_;
  inline static LocalizationServer* server_ = nullptr;
  inline static std::thread* thread_ = nullptr;
  inline static int port_ = 0;
};

}  // namespace
}  // namespace obscura
