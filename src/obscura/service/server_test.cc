// The service end to end on a small fountain-P11 map: a server on a free loopback port,
// the client library against it, every documented refusal, overload. The CLI against it
// (client, serve, SIGTERM) is in apps/obscura/cmd_serve_test.cc.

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

std::string post_request(const std::string& body, const std::string& content_type, size_t content_length,
                         const std::string& key = kApiKey) {
  return testing::localize_request(body, content_type, content_length, key);
}

// A bilevel PNG whose header claims 20000x20000 pixels (valid CRC): a decompression bomb.
std::string png_claiming_20000_squared() {
  cv::Mat small(16, 16, CV_8UC1, cv::Scalar(255));
  std::string png = encode_image(small, ImageFormat::bilevel_png);
  for (const int offset : {16, 20}) {
    for (int k = 0; k < 4; ++k) png[offset + k] = static_cast<char>(20000u >> (24 - 8 * k));
  }
  const uint32_t crc = crc32(0, reinterpret_cast<const Bytef*>(png.data() + 12), 17);
  for (int k = 0; k < 4; ++k) png[29 + k] = static_cast<char>(crc >> (24 - 8 * k));
  return png;
}

bool same_pose(const nlohmann::json& a, const nlohmann::json& b) { return a["qvec"] == b["qvec"] && a["tvec"] == b["tvec"]; }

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

ServerOptions small_server_options() {
  ServerOptions options;
  options.port = 0;
  options.threads = 1;
  options.queue_capacity = 1;
  options.limits.read_timeout_s = 1;
  options.limits.max_request_bytes = 1 << 20;
  return options;
}

std::string gzip(const std::string& bytes) {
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

std::string error_type_of(const std::string& response) {
  const size_t body = response.find("\r\n\r\n");
  if (body == std::string::npos) return "";
  const nlohmann::json json = nlohmann::json::parse(response.substr(body + 4), nullptr, false);
  return json.is_object() && json.contains("error") ? json["error"].value("type", "") : "";
}

std::string round_trip(int port, const std::string& request) {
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
    const MapInfo info = c.map_info();
    const QueryEncoder encoder(info, info.client_computes_descriptor ? std::optional(c.vocabulary()) : std::nullopt,
                               testing::shared_models_dir());
    return encoder.encode(read_image(scene().image(name)), name, 0);
  }

  static fs::path map_;
  static LocalizationServer* server_;
  static std::thread* thread_;
  static int port_;
};
fs::path ServerTest::map_;
LocalizationServer* ServerTest::server_ = nullptr;
std::thread* ServerTest::thread_ = nullptr;
int ServerTest::port_ = 0;

TEST_F(ServerTest, MapEndpointTellsTheSchemeWithoutServerPaths) {
  ServiceClient c = client();
  const MapInfo info = c.map_info();
  EXPECT_EQ(info.scheme.method, "canny");
  EXPECT_EQ(info.query_form, "two-valued");
  EXPECT_EQ(info.references, 5);
  EXPECT_TRUE(info.client_computes_descriptor);
  const ServiceReply reply = c.get("/v1/map");
  EXPECT_EQ(reply.body.dump().find(map_.parent_path().string()), std::string::npos) << reply.body.dump();
  EXPECT_EQ(c.get("/healthz").status, 200);
  EXPECT_EQ(c.get("/v1/nothing").status, 404);
}

TEST_F(ServerTest, PosesEqualTheLibraryForTheSameInputsAndSeed) {
  const Localizer library(map_, {testing::shared_models_dir(), std::nullopt});
  ServiceClient c = client();
  int localized = 0;
  for (const std::string& name : scene().queries) {
    for (const PoseSolver solver : {PoseSolver::kE5p1, PoseSolver::kLocalTriangulation}) {
      QueryOptions remote;
      remote.solver = pose_solver_name(solver);
      remote.ransac_seed = 7;
      const ServiceReply reply = c.localize(encoded(name), name, scene().camera(name), remote);
      ASSERT_EQ(reply.status, 200) << reply.body.dump();

      QueryInput query;
      query.name = name;
      query.image = read_image(scene().image(name));
      query.camera = scene().camera(name);
      LocalizeOptions options;
      options.solver = solver;
      options.ransac.seed = 7;
      const nlohmann::json expected = localization_result_to_json(library.localize(query, options));
      ASSERT_EQ(reply.body["localized"], expected["localized"]) << name << " " << remote.solver.value();
      EXPECT_EQ(reply.body["inliers"], expected["inliers"]) << name;
      if (expected["localized"]) {
        EXPECT_TRUE(same_pose(reply.body["pose"], expected["pose"])) << name << reply.body["pose"].dump();
        ++localized;
      }
    }
  }
  EXPECT_GE(localized, 4);  // at least 0005 and one end query with both solvers
}

TEST_F(ServerTest, MalformedRequestsGetTheirDocumentedStatusAndServingContinues) {
  const std::string name = "0005.jpg";
  const std::string boundary = "obscura-test-boundary";
  const std::string multipart = "multipart/form-data; boundary=" + boundary;
  const std::string camera_json = query_json(name, scene().camera(name), {}).dump();
  const EncodedQuery good = encoded(name);
  auto send = [&](const std::string& request) {
    RawConnection connection(port_);
    EXPECT_TRUE(connection.connected());
    connection.send(request);
    return connection.receive_all();
  };
  auto body_of = [&](const std::vector<MultipartPart>& parts) { return multipart_body(parts, boundary); };
  auto post = [&](const std::string& body, const std::string& key = kApiKey) {
    return send(post_request(body, multipart, body.size(), key));
  };

  const std::string photo = read_file(scene().image(name));  // the original photo, as PNG
  struct Case {
    std::string what, response;
    int status;
    std::string type;
  };
  const std::string valid = body_of({{"image", good.image, "image/png"}, {"query", camera_json, "application/json"}});
  const std::vector<Case> cases = {
      {"malformed JSON", post(body_of({{"image", good.image, "image/png"}, {"query", "{\"camera\": ", "application/json"}})),
       400, "bad_request"},
      {"truncated multipart", send(post_request(valid.substr(0, valid.size() / 2), multipart, valid.size() / 2)), 400,
       "bad_request"},
      {"a non-image", post(body_of({{"image", "hello, not an image", "image/png"}, {"query", camera_json, "application/json"}})),
       415, "unsupported_media_type"},
      {"a PNG claiming 20000x20000",
       post(body_of({{"image", png_claiming_20000_squared(), "image/png"}, {"query", camera_json, "application/json"}})),
       413, "payload_too_large"},
      {"a wrong API key", post(valid, "wrong-key-0123456789"), 401, "unauthorized"},
      {"a missing API key", post(valid, ""), 401, "unauthorized"},
      {"a photo sent to a borders map",
       post(body_of({{"image", photo, "image/png"}, {"query", camera_json, "application/json"}})), 422, "not_in_scheme"},
      {"not multipart", send(post_request(camera_json, "application/json", camera_json.size())), 415,
       "unsupported_media_type"},
      {"a camera of another size",
       post(body_of({{"image", good.image, "image/png"},
                     {"query", query_json(name, scene().camera(name).scaled(0.5), {}).dump(), "application/json"}})),
       400, "bad_request"},
  };
  for (const Case& c : cases) {
    EXPECT_EQ(status_of(c.response), c.status) << c.what << "\n" << c.response.substr(0, 400);
    const size_t body = c.response.find("\r\n\r\n");
    ASSERT_NE(body, std::string::npos) << c.what;
    const nlohmann::json json = nlohmann::json::parse(c.response.substr(body + 4), nullptr, false);
    ASSERT_TRUE(json.is_object()) << c.what << ": " << c.response.substr(body + 4);
    EXPECT_EQ(json["error"]["type"], c.type) << c.what;
    EXPECT_EQ(c.response.find(map_.parent_path().string()), std::string::npos) << c.what << " names a server path";
    if (c.status == 422) {
      EXPECT_NE(json["error"]["message"].get<std::string>().find("not in the map's scheme"), std::string::npos);
    }
  }

  // Still serving, and serving the same answer as before.
  const ServiceReply after = client().localize(good, name, scene().camera(name), {});
  ASSERT_EQ(after.status, 200);
  EXPECT_TRUE(after.body["localized"].get<bool>()) << after.body.dump();
  const std::string metrics = client().get("/metrics").body.get<std::string>();
  for (const std::string type : {"bad_request", "unsupported_media_type", "payload_too_large", "unauthorized",
                                 "not_in_scheme"}) {
    EXPECT_NE(metrics.find("obscura_errors_total{type=\"" + type + "\"}"), std::string::npos) << type << metrics;
  }
  EXPECT_NE(metrics.find("obscura_requests_total{endpoint=\"/v1/localize\",code=\"422\"}"), std::string::npos);
}

TEST_F(ServerTest, FullQueueAnswers503AndRecovers) {
  ServerOptions options;
  options.port = 0;
  options.threads = 1;
  options.queue_capacity = 0;
  options.limits.read_timeout_s = 2;
  LocalizationServer small(map_, {testing::shared_models_dir(), std::nullopt}, options);
  const int port = small.bind();
  std::thread serving([&] { small.serve(); });
  {
    // A client that sends half a request holds the only worker until the read timeout.
    RawConnection slow(port);
    slow.send("GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\n");
    std::this_thread::sleep_for(300ms);
    ServiceClient c("http://127.0.0.1:" + std::to_string(port), {});
    const ServiceReply refused = c.get("/healthz");
    EXPECT_EQ(refused.status, 503);
    EXPECT_EQ(refused.body["error"]["type"], "overloaded");
  }
  ServiceClient c("http://127.0.0.1:" + std::to_string(port), {});
  int status = 0;
  for (int i = 0; i < 100 && status != 200; ++i, std::this_thread::sleep_for(50ms)) status = c.get("/healthz").status;
  EXPECT_EQ(status, 200);
  small.stop();
  serving.join();
}

// Issue 18, defect 1: a gzip body was inflated without a limit (573 KiB took the server
// from 475 to 3,135 MiB). Encoded bodies are refused from the head.
TEST_F(ServerTest, CompressedBodiesAreRefusedBeforeInflating) {
  RunningServer server(map_, small_server_options());
  const std::string bomb = gzip(std::string(16 << 20, 'A'));  // 16 MiB in ~16 KiB
  ASSERT_LT(bomb.size(), 64u << 10);
  const std::string request = "POST /v1/localize HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: multipart/form-data; "
                              "boundary=b\r\nContent-Encoding: gzip\r\nContent-Length: " +
                              std::to_string(bomb.size()) + "\r\n\r\n" + bomb;
  const std::string response = round_trip(server.port(), request);
  EXPECT_EQ(status_of(response), 415) << response.substr(0, 300);
  EXPECT_EQ(error_type_of(response), "unsupported_media_type");
  EXPECT_NE(response.find("Content-Encoding"), std::string::npos) << response;
}

// Issue 18, defect 2: chunked bodies ignored --max-request-bytes (300 MiB accepted) and
// a POST without Content-Length was read until the client closed.
TEST_F(ServerTest, ChunkedBodiesAndBodiesWithoutLengthAreBounded) {
  RunningServer server(map_, small_server_options());  // 1 MiB
  {
    RawConnection connection(server.port());
    ASSERT_TRUE(connection.connected());
    connection.send("POST /v1/localize HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: multipart/form-data; "
                    "boundary=b\r\nTransfer-Encoding: chunked\r\n\r\n");
    std::string part = "--b\r\nContent-Disposition: form-data; name=\"image\"; filename=\"q\"\r\n\r\n";
    connection.send(fmt::format("{:x}\r\n{}\r\n", part.size(), part));
    const std::string chunk(64 << 10, 'x');
    for (int i = 0; i < 48; ++i) connection.send(fmt::format("{:x}\r\n{}\r\n", chunk.size(), chunk));  // 3 MiB
    connection.send("0\r\n\r\n");
    const std::string response = connection.receive_all();
    EXPECT_EQ(status_of(response), 413) << response.substr(0, 300);
    EXPECT_EQ(error_type_of(response), "payload_too_large");
  }
  {
    // No length and no chunked: answered at once, not after the client closes.
    RawConnection connection(server.port());
    ASSERT_TRUE(connection.connected());
    connection.send("POST /v1/localize HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: multipart/form-data; "
                    "boundary=b\r\n\r\n--b\r\n");
    const std::string response = connection.receive_all();
    EXPECT_EQ(status_of(response), 411) << response.substr(0, 300);
    EXPECT_EQ(error_type_of(response), "length_required");
  }
  // A body on an endpoint that takes none is not read either.
  const std::string response = round_trip(
      server.port(), "POST /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nTransfer-Encoding: chunked\r\n\r\n10\r\n");
  EXPECT_EQ(status_of(response), 404) << response.substr(0, 300);
}

// Issue 18, defect 3: threads + queue + 1 connections sending a byte a second (or ~100
// idle ones) left /healthz and /v1/localize unanswered, and --read-timeout never cut
// a sender that keeps trickling.
TEST_F(ServerTest, SlowSendersAreCutAtTheDeadlineAndNeverKeepOthersFromAnAnswer) {
  RunningServer server(map_, small_server_options());  // 1 worker, 1 waiting, 1 s to send a request
  const auto start = std::chrono::steady_clock::now();
  constexpr int kTricklers = 5;
  std::vector<int> statuses(kTricklers, 0);
  std::vector<double> seconds(kTricklers, 0);
  std::vector<std::thread> tricklers;
  for (int t = 0; t < kTricklers; ++t) {
    tricklers.emplace_back([&, t] {
      RawConnection connection(server.port());
      connection.send("GET /healthz HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ");
      // One byte every 100 ms for up to 4 s: each read is quick, the request never ends.
      for (int i = 0; i < 40 && std::chrono::steady_clock::now() - start < 4s; ++i) {
        connection.send("a");
        std::this_thread::sleep_for(100ms);
        if (connection.answered()) break;
      }
      const std::string response = connection.receive_all();
      statuses[t] = status_of(response);
      seconds[t] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    });
  }
  std::this_thread::sleep_for(300ms);
  std::vector<std::unique_ptr<RawConnection>> idle;
  for (int i = 0; i < 100; ++i) idle.push_back(std::make_unique<RawConnection>(server.port()));
  ClientOptions quick;
  quick.timeout_s = 2;
  quick.connect_timeout_s = 2;
  for (const std::string path : {"/healthz", "/v1/map"}) {
    ServiceClient client(server.url(), quick);
    const ServiceReply reply = client.get(path);  // throws when no answer comes
    EXPECT_TRUE(reply.status == 200 || reply.status == 503) << path << " " << reply.status;
  }
  for (std::thread& thread : tricklers) thread.join();
  int cut = 0;
  for (int t = 0; t < kTricklers; ++t) {
    EXPECT_TRUE(statuses[t] == 408 || statuses[t] == 503) << t << ": " << statuses[t];
    if (statuses[t] == 408) {
      ++cut;
      EXPECT_LT(seconds[t], 3.5) << "cut by the 1 s deadline, not by the end of the trickle";
    }
  }
  EXPECT_GE(cut, 1);
  idle.clear();
  ServiceClient client(server.url(), quick);
  int status = 0;
  for (int i = 0; i < 100 && status != 200; ++i, std::this_thread::sleep_for(50ms)) status = client.get("/healthz").status;
  EXPECT_EQ(status, 200);
}

// Issue 18, defect 5: a second server on a port in use started (SO_REUSEPORT) and the
// kernel split the connections between the two.
TEST_F(ServerTest, SecondServerOnAPortInUseFailsWithPortInUse) {
  RunningServer first(map_, small_server_options());
  ServerOptions options = small_server_options();
  options.port = first.port();
  LocalizationServer second(map_, {testing::shared_models_dir(), std::nullopt}, options);
  try {
    second.bind();
    ADD_FAILURE() << "a second server bound port " << first.port();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("port in use"), std::string::npos) << e.what();
  }
}

// Issue 18, defect 7: Content-Length -5 was a 413, a long URL a 413 saying "HTTP 414",
// a 10 KB header a 400 saying "truncated multipart", camera width 1e400 a 500.
TEST_F(ServerTest, BadLengthsLongUrlsAndLongHeadersGetTheirOwnStatus) {
  const std::string head = "Host: 127.0.0.1\r\nAuthorization: Bearer " + kApiKey + "\r\n";
  const std::string negative = round_trip(
      port_, "POST /v1/localize HTTP/1.1\r\n" + head +
                 "Content-Type: multipart/form-data; boundary=b\r\nContent-Length: -5\r\n\r\n");
  EXPECT_EQ(status_of(negative), 400) << negative.substr(0, 300);
  EXPECT_NE(negative.find("Content-Length"), std::string::npos) << negative;

  const std::string long_url = round_trip(port_, "GET /healthz?" + std::string(10000, 'a') + " HTTP/1.1\r\n" + head + "\r\n");
  EXPECT_EQ(status_of(long_url), 414) << long_url.substr(0, 300);
  EXPECT_EQ(error_type_of(long_url), "uri_too_long");
  const std::string longer_url =
      round_trip(port_, "GET /healthz?" + std::string(200000, 'a') + " HTTP/1.1\r\n" + head + "\r\n");
  EXPECT_EQ(status_of(longer_url), 414) << longer_url.substr(0, 300);

  const std::string long_header =
      round_trip(port_, "GET /healthz HTTP/1.1\r\n" + head + "X-Long: " + std::string(10000, 'a') + "\r\n\r\n");
  EXPECT_EQ(status_of(long_header), 431) << long_header.substr(0, 300);
  EXPECT_EQ(error_type_of(long_header), "headers_too_large");
  std::string many_headers = "GET /healthz HTTP/1.1\r\n" + head;
  for (int i = 0; i < 2000; ++i) many_headers += "X-H" + std::to_string(i) + ": " + std::string(60, 'a') + "\r\n";
  const std::string too_many = round_trip(port_, many_headers + "\r\n");
  EXPECT_EQ(status_of(too_many), 431) << too_many.substr(0, 300);

  const std::string name = "0005.jpg";
  const EncodedQuery good = encoded(name);
  nlohmann::json query = query_json(name, scene().camera(name), {});
  std::string query_text = query.dump();
  const std::string width = "\"width\":" + std::to_string(scene().camera(name).width);
  query_text.replace(query_text.find(width), width.size(), "\"width\":1e400");
  const std::string body =
      multipart_body({{"image", good.image, "image/png"}, {"query", query_text, "application/json"}}, "b");
  const std::string huge_width = round_trip(port_, post_request(body, "multipart/form-data; boundary=b", body.size()));
  EXPECT_EQ(status_of(huge_width), 400) << huge_width.substr(0, 300);
}

// Issue 18, defect 4: a progressive JPEG with 2,000 scans cost a worker 49 s, decoded
// before the scheme check. A JPEG sent to a lossless scheme is refused undecoded.
TEST_F(ServerTest, JpegToALosslessSchemeIsRefusedBeforeDecoding) {
  const std::string name = "0005.jpg";
  cv::Mat photo = read_image(scene().image(name));
  std::vector<uchar> jpeg;
  cv::imencode(".jpg", photo, jpeg, {cv::IMWRITE_JPEG_PROGRESSIVE, 1});
  std::string bytes(jpeg.begin(), jpeg.end());
  // Repeat the last scan until the file holds thousands of them.
  const size_t last_scan = bytes.rfind("\xFF\xDA");
  const std::string scan = bytes.substr(last_scan, bytes.size() - 2 - last_scan);
  std::string many = bytes.substr(0, bytes.size() - 2);
  for (int i = 0; i < 2000 && many.size() < (8u << 20); ++i) many += scan;
  many += "\xFF\xD9";
  const std::string camera_json = query_json(name, scene().camera(name), {}).dump();
  const std::string body =
      multipart_body({{"image", many, "image/jpeg"}, {"query", camera_json, "application/json"}}, "b");
  const std::string response = round_trip(port_, post_request(body, "multipart/form-data; boundary=b", body.size()));
  EXPECT_EQ(status_of(response), 422) << response.substr(0, 400);
  EXPECT_NE(response.find("it is a JPEG"), std::string::npos) << response.substr(0, 400);
}


// TLS: the server with TLS certificate and key options and the client library over https,
// verified against the test's own self-signed certificate.
TEST_F(ServerTest, LocalizesOverHttps) {
  const testing::TlsFiles files = testing::make_self_signed_certificate(testing::temp_dir("service_tls"), "127.0.0.1");
  ServerOptions options = small_server_options();
  options.limits.read_timeout_s = 10;
  options.tls_certificate = files.certificate;
  options.tls_private_key = files.key;
  RunningServer server(map_, options);
  const std::string url = "https://127.0.0.1:" + std::to_string(server.port());
  ClientOptions trusted;
  trusted.ca_file = files.certificate;
  ServiceClient client(url, trusted);
  const std::string name = "0005.jpg";
  const ServiceReply reply = client.localize(encoded(name), name, scene().camera(name), {});
  ASSERT_EQ(reply.status, 200) << reply.body.dump();
  EXPECT_TRUE(reply.body["localized"].get<bool>()) << reply.body.dump();
}

}  // namespace
}  // namespace obscura
