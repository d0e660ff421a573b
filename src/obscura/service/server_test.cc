// The service end to end on a small fountain-P11 map: a server on a free loopback port,
// the client library and CLI against it, every documented refusal, overload, SIGTERM.

#include "obscura/service/server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include <gtest/gtest.h>

#include "obscura/io/image_codec.h"
#include "obscura/localization/localization_json.h"
#include "obscura/service/client.h"
#include "obscura/testing/process.h"
#include "obscura/testing/small_maps.h"
#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"

extern char** environ;

namespace obscura {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kApiKey = "test-key-0123456789abcdef";

// A plain TCP connection to the loopback server, for requests no HTTP client would send
// (truncated bodies, bodies sent in pieces).
class RawConnection {
 public:
  explicit RawConnection(int port) {
    socket_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in address{};
    address.sin_family = AF_INET;
    address.sin_port = htons(static_cast<uint16_t>(port));
    address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    connected_ = ::connect(socket_, reinterpret_cast<sockaddr*>(&address), sizeof(address)) == 0;
  }
  ~RawConnection() { ::close(socket_); }
  bool connected() const { return connected_; }
  void send(std::string_view bytes) {
    while (!bytes.empty()) {
      const ssize_t sent = ::send(socket_, bytes.data(), bytes.size(), MSG_NOSIGNAL);
      if (sent <= 0) return;
      bytes.remove_prefix(static_cast<size_t>(sent));
    }
  }
  // Everything until the server closes the connection.
  std::string receive_all() {
    std::string response;
    char buffer[4096];
    for (ssize_t n; (n = ::recv(socket_, buffer, sizeof(buffer), 0)) > 0;) response.append(buffer, n);
    return response;
  }

 private:
  int socket_ = -1;
  bool connected_ = false;
};

int status_of(const std::string& response) {
  return response.size() > 12 ? std::stoi(response.substr(9, 3)) : 0;
}

struct Part {
  std::string name, content, content_type;
};

std::string multipart_body(const std::vector<Part>& parts, const std::string& boundary) {
  std::string body;
  for (const Part& part : parts) {
    body += "--" + boundary + "\r\nContent-Disposition: form-data; name=\"" + part.name + "\"";
    if (part.name == "image") body += "; filename=\"query\"";
    body += "\r\nContent-Type: " + part.content_type + "\r\n\r\n" + part.content + "\r\n";
  }
  return body + "--" + boundary + "--\r\n";
}

std::string post_request(const std::string& body, const std::string& content_type, size_t content_length,
                         const std::string& key = kApiKey) {
  std::string request = "POST /v1/localize HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: " + content_type +
                        "\r\nContent-Length: " + std::to_string(content_length) + "\r\n";
  if (!key.empty()) request += "Authorization: Bearer " + key + "\r\n";
  return request + "\r\n" + body;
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

  std::string valid_body(const std::string& name, const std::string& boundary) const {
    const EncodedQuery query = encoded(name);
    return multipart_body({{"image", query.image, "image/png"},
                           {"query", query_json(name, scene().camera(name), {}).dump(), "application/json"},
                           {"global_descriptor", encode_global_descriptor(*query.global_descriptor),
                            "application/octet-stream"}},
                          boundary);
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

TEST_F(ServerTest, PosesEqualTheLibraryAndTheCliForTheSameInputsAndSeed) {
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

  // The CLI on the original photo, the same seed: the same pose as the service.
  const std::string name = "0005.jpg";
  const testing::CommandResult cli = testing::run_command(
      testing::shell_quote(testing::cli_path()) + " --models-dir " + testing::shell_quote(testing::shared_models_dir()) +
      " localize --json --map " + testing::shell_quote(map_) + " --image " +
      testing::shell_quote(scene().image(name)) + " --camera " + testing::shell_quote(scene().camera(name).to_string()) +
      " --ransac-seed 7 2>/dev/null");
  ASSERT_EQ(cli.exit_code, 0) << cli.output;
  const nlohmann::json from_cli = nlohmann::json::parse(cli.output);
  QueryOptions remote;
  remote.ransac_seed = 7;
  const ServiceReply reply = c.localize(encoded(name), name, scene().camera(name), remote);
  ASSERT_EQ(reply.status, 200);
  EXPECT_TRUE(same_pose(reply.body["pose"], from_cli["pose"])) << reply.body["pose"] << " vs " << from_cli["pose"];
  const nlohmann::json& pose = reply.body["pose"];
  Rigid3d cam_from_world;
  cam_from_world.rotation = Eigen::Quaterniond(pose["qvec"][0], pose["qvec"][1], pose["qvec"][2], pose["qvec"][3]);
  cam_from_world.translation = Eigen::Vector3d(pose["tvec"][0], pose["tvec"][1], pose["tvec"][2]);
  EXPECT_LT(center_distance(cam_from_world, scene().cam_from_world(name)), 0.1);
  EXPECT_LT(rotation_distance_deg(cam_from_world, scene().cam_from_world(name)), 1.0);
}

TEST_F(ServerTest, ClientCliPrintsThePoseOfLocalizeAndBenchReports) {
  const fs::path key_file = testing::temp_dir("service_cli") / "key.txt";
  write_file_atomic(key_file, kApiKey + "\n");
  const std::string name = "0005.jpg";
  const std::string common = testing::shell_quote(testing::cli_path()) + " --quiet --models-dir " +
                             testing::shell_quote(testing::shared_models_dir());
  const std::string query = " --image " + testing::shell_quote(scene().image(name)) + " --camera " +
                            testing::shell_quote(scene().camera(name).to_string()) + " --ransac-seed 3";
  const testing::CommandResult local =
      testing::run_command(common + " localize --map " + testing::shell_quote(map_) + query);
  ASSERT_EQ(local.exit_code, 0) << local.output;
  auto client = [&](const std::string& subcommand) {
    return common + " client " + subcommand + " --server " + url() + " --api-key-file " +
           testing::shell_quote(key_file) + query;
  };
  const testing::CommandResult remote = testing::run_command(client("localize"));
  ASSERT_EQ(remote.exit_code, 0) << remote.output;
  EXPECT_EQ(remote.output, local.output);  // `name qw qx qy qz tx ty tz`, the same digits

  const testing::CommandResult no_key = testing::run_command(
      common + " client localize --server " + url() + query + " 2>&1");
  EXPECT_EQ(no_key.exit_code, 1);
  EXPECT_NE(no_key.output.find("401 (unauthorized)"), std::string::npos) << no_key.output;

  const testing::CommandResult bench = testing::run_command(
      client("bench") + " --concurrency 2 --duration 1");
  ASSERT_EQ(bench.exit_code, 0) << bench.output;
  const nlohmann::json report = nlohmann::json::parse(bench.output);
  EXPECT_EQ(report["errors"], 0);
  EXPECT_GE(report["requests"].get<int>(), 1);
  EXPECT_GT(report["requests_per_second"].get<double>(), 0);
  EXPECT_GE(report["latency_ms"]["p99"].get<double>(), report["latency_ms"]["p50"].get<double>());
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
  auto body_of = [&](const std::vector<Part>& parts) { return multipart_body(parts, boundary); };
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

TEST_F(ServerTest, SigtermFinishesTheRequestInFlightAndExitsZero) {
  int out[2];
  ASSERT_EQ(pipe(out), 0);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, out[0]);
  const std::string cli = testing::cli_path().string(), models = testing::shared_models_dir().string(),
                    map = map_.string();
  std::vector<std::string> argv_strings = {cli, "--quiet", "--models-dir", models, "serve", "--map", map, "--port", "0"};
  std::vector<char*> argv;
  for (std::string& s : argv_strings) argv.push_back(s.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, cli.c_str(), &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  close(out[1]);
  std::string line;
  char c = 0;
  while (read(out[0], &c, 1) == 1 && c != '\n') line += c;
  close(out[0]);
  const size_t colon = line.rfind(':', line.find(" ("));
  ASSERT_NE(colon, std::string::npos) << "unexpected first line: " << line;
  const int port = std::stoi(line.substr(colon + 1));

  const std::string boundary = "b0undary";
  const std::string body = valid_body("0005.jpg", boundary);
  const std::string request = post_request(body, "multipart/form-data; boundary=" + boundary, body.size(), "");
  RawConnection connection(port);
  ASSERT_TRUE(connection.connected());
  connection.send(request.substr(0, request.size() / 2));
  std::this_thread::sleep_for(200ms);
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  std::this_thread::sleep_for(200ms);
  connection.send(request.substr(request.size() / 2));
  const std::string response = connection.receive_all();
  EXPECT_EQ(status_of(response), 200) << response.substr(0, 400);
  EXPECT_NE(response.find("\"localized\":true"), std::string::npos) << response.substr(0, 400);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  // Stopped: nothing listens any more.
  EXPECT_FALSE(RawConnection(port).connected());
}

}  // namespace
}  // namespace obscura
