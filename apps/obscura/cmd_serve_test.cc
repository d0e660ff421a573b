// `obscura localize`, `obscura client` and `obscura serve` run as a user would, against
// a server on a free loopback port (small fountain-P11 map, canny).

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_support.h"
#include "obscura/io/image_codec.h"
#include "obscura/service/client.h"
#include "obscura/service/server.h"
#include "obscura/testing/loopback_http.h"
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

bool same_pose(const nlohmann::json& a, const nlohmann::json& b) { return a["qvec"] == b["qvec"] && a["tvec"] == b["tvec"]; }

class ServeCliTest : public ::testing::Test {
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
  static ServiceClient client() {
    ClientOptions options;
    options.api_key = kApiKey;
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
fs::path ServeCliTest::map_;
LocalizationServer* ServeCliTest::server_ = nullptr;
std::thread* ServeCliTest::thread_ = nullptr;
int ServeCliTest::port_ = 0;

TEST_F(ServeCliTest, LocalizeGivesTheServicesPoseForTheSameSeed) {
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
  const ServiceReply reply = client().localize(encoded(name), name, scene().camera(name), remote);
  ASSERT_EQ(reply.status, 200);
  EXPECT_TRUE(same_pose(reply.body["pose"], from_cli["pose"])) << reply.body["pose"] << " vs " << from_cli["pose"];
  const nlohmann::json& pose = reply.body["pose"];
  Rigid3d cam_from_world;
  cam_from_world.rotation = Eigen::Quaterniond(pose["qvec"][0], pose["qvec"][1], pose["qvec"][2], pose["qvec"][3]);
  cam_from_world.translation = Eigen::Vector3d(pose["tvec"][0], pose["tvec"][1], pose["tvec"][2]);
  EXPECT_LT(center_distance(cam_from_world, scene().cam_from_world(name)), 0.1);
  EXPECT_LT(rotation_distance_deg(cam_from_world, scene().cam_from_world(name)), 1.0);
}

TEST_F(ServeCliTest, ClientPrintsThePoseOfLocalizeAndBenchReports) {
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

TEST_F(ServeCliTest, SigtermFinishesTheRequestInFlightAndExitsZero) {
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
  const std::string name = "0005.jpg";
  const EncodedQuery query = encoded(name);
  const std::string body = testing::multipart_body(
      {{"image", query.image, "image/png"},
       {"query", query_json(name, scene().camera(name), {}).dump(), "application/json"},
       {"global_descriptor", encode_global_descriptor(*query.global_descriptor), "application/octet-stream"}},
      boundary);
  const std::string request =
      testing::localize_request(body, "multipart/form-data; boundary=" + boundary, body.size(), "");
  testing::RawConnection connection(port);
  ASSERT_TRUE(connection.connected());
  connection.send(request.substr(0, request.size() / 2));
  std::this_thread::sleep_for(200ms);
  ASSERT_EQ(kill(pid, SIGTERM), 0);
  std::this_thread::sleep_for(200ms);
  connection.send(request.substr(request.size() / 2));
  const std::string response = connection.receive_all();
  EXPECT_EQ(testing::status_of(response), 200) << response.substr(0, 400);
  EXPECT_NE(response.find("\"localized\":true"), std::string::npos) << response.substr(0, 400);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  EXPECT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  // Stopped: nothing listens any more.
  EXPECT_FALSE(testing::RawConnection(port).connected());
}

}  // namespace
}  // namespace obscura
