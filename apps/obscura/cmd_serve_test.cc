// `obscura localize`, `obscura client` and `obscura serve` run as a user would: `serve`
// on a free loopback port with the small fountain-P11 map (canny).

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_support.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/io/image_codec.h"
#include "obscura/service/client.h"
#include "obscura/service/request_parsing.h"
#include "obscura/testing/loopback_http.h"
#include "obscura/testing/process.h"
#include "obscura/testing/small_maps.h"
#include "obscura/testing/testing.h"
#include "obscura/testing/tls_certificates.h"
#include "obscura/util/atomic_file.h"

extern char** environ;

namespace obscura {
namespace {
namespace fs = std::filesystem;
using namespace std::chrono_literals;

const std::string kApiKey = "test-key-0123456789abcdef";

bool same_pose(const nlohmann::json& a, const nlohmann::json& b) { return a["qvec"] == b["qvec"] && a["tvec"] == b["tvec"]; }

// `obscura serve` started as a user would, on a free port.
struct ServeProcess {
  pid_t pid = 0;
  int port = 0;
};

ServeProcess start_serve(const fs::path& map, const std::vector<std::string>& options) {
  int out[2];
  if (pipe(out) != 0) return {};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out[1], STDOUT_FILENO);
  posix_spawn_file_actions_addclose(&actions, out[0]);
  const std::string cli = testing::cli_path().string();
  std::vector<std::string> argv_strings = {cli, "--quiet", "--models-dir", testing::shared_models_dir().string(),
                                           "serve", "--map", map.string(), "--port", "0"};
  argv_strings.insert(argv_strings.end(), options.begin(), options.end());
  std::vector<char*> argv;
  for (std::string& argument : argv_strings) argv.push_back(argument.data());
  argv.push_back(nullptr);
  ServeProcess serve;
  const int spawned = posix_spawn(&serve.pid, cli.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(out[1]);
  // The first line: "obscura serve: listening on http://127.0.0.1:PORT (...)".
  std::string line;
  char c = 0;
  while (spawned == 0 && read(out[0], &c, 1) == 1 && c != '\n') line += c;
  close(out[0]);
  const size_t colon = line.rfind(':', line.find(" ("));
  if (spawned != 0 || colon == std::string::npos) return {};
  serve.port = std::stoi(line.substr(colon + 1));
  return serve;
}

// SIGTERM, then the exit status (-1 when it did not exit normally).
int stop_serve(const ServeProcess& serve) {
  if (serve.pid <= 0 || kill(serve.pid, SIGTERM) != 0) return -1;
  int status = 0;
  if (waitpid(serve.pid, &status, 0) != serve.pid || !WIFEXITED(status)) return -1;
  return WEXITSTATUS(status);
}

class ServeCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (testing::shared_data_dir().empty() || testing::shared_models_dir().empty()) return;
    map_ = testing::small_fountain().map("canny");
    key_file_ = testing::temp_dir("serve_cli") / "key.txt";
    write_file_atomic(key_file_, kApiKey + "\n");
    server_ = start_serve(map_, {"--threads", "2", "--api-key-file", key_file_.string()});
  }
  static void TearDownTestSuite() { stop_serve(server_); }

  void SetUp() override {
    OBSCURA_REQUIRE_DATA();
    OBSCURA_REQUIRE_MODELS();
    ASSERT_GT(server_.port, 0) << "obscura serve did not start";
  }

  static std::string url() { return "http://127.0.0.1:" + std::to_string(server_.port); }
  static ServiceClient client() {
    ClientOptions options;
    options.api_key = kApiKey;
    return ServiceClient(url(), options);
  }
  const testing::SmallFountain& scene() const { return testing::small_fountain(); }

  // What `obscura client localize` sends for one photo.
  EncodedQuery encoded(const std::string& name) const {
    ServiceClient c = client();
    return query_encoder_for(c, testing::shared_models_dir()).encode(read_image(scene().image(name)), name, 0);
  }

  static fs::path map_, key_file_;
  static ServeProcess server_;
};
fs::path ServeCliTest::map_, ServeCliTest::key_file_;
ServeProcess ServeCliTest::server_;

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
           testing::shell_quote(key_file_) + query;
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
  // The client's own time: obfuscation beside the descriptor of the original, so the whole
  // takes at least the longer of the two.
  const nlohmann::json& own = report["client_ms"];
  EXPECT_GT(own["obfuscate"].get<double>(), 0);
  EXPECT_GT(own["descriptor"].get<double>(), 0);
  EXPECT_GE(own["total"].get<double>(), std::max(own["obfuscate"].get<double>(), own["descriptor"].get<double>()));
}

TEST_F(ServeCliTest, SigtermFinishesTheRequestInFlightAndExitsZero) {
  const ServeProcess serve = start_serve(map_, {});
  ASSERT_GT(serve.port, 0);
  const int port = serve.port;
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
  std::thread stopping([&] { EXPECT_EQ(stop_serve(serve), 0); });
  std::this_thread::sleep_for(200ms);
  connection.send(request.substr(request.size() / 2));
  const std::string response = connection.receive_all();
  EXPECT_EQ(testing::status_of(response), 200) << response.substr(0, 400);
  EXPECT_NE(response.find("\"localized\":true"), std::string::npos) << response.substr(0, 400);
  stopping.join();
  // Stopped: nothing listens any more.
  EXPECT_FALSE(testing::RawConnection(port).connected());
}

// Minor page faults of a process so far (field 10 of /proc/PID/stat; the fields after the
// name start at 3).
long minor_faults(pid_t pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  std::istringstream fields(text.substr(text.rfind(')') + 2));
  std::string field;
  for (int i = 0; i < 7 && fields >> field; ++i) {
  }
  long faults = -1;
  fields >> faults;
  return faults;
}

// All threads allocate from one malloc arena (apps/obscura/malloc_tuning.h), whose freed
// memory stays in the process: a query then faults in few fresh pages. Against a server
// started with glibc's own per-thread arenas (a user's MALLOC_ARENA_MAX, which is left as
// it is), whose arenas hand their memory back after each query.
TEST_F(ServeCliTest, QueriesReuseTheMemoryOfTheQueriesBefore) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "sanitizer builds keep their own allocator";
#endif
  const std::string name = "0005.jpg";
  const EncodedQuery query = encoded(name);
  // Two queries warm the server up; the faults of the four after them are counted. One
  // query alone is not enough: with two threads, a query can land on a thread whose arena
  // still holds the memory of an earlier one and fault in nothing (1 run in 10).
  auto faults_after_two_queries = [&](const ServeProcess& serve) {
    ClientOptions options;
    ServiceClient remote("http://127.0.0.1:" + std::to_string(serve.port), options);
    long before = 0;
    for (int q = 0; q < 6; ++q) {
      if (q == 2) before = minor_faults(serve.pid);
      EXPECT_EQ(remote.localize(query, name, scene().camera(name), {}).status, 200);
    }
    return minor_faults(serve.pid) - before;
  };
  const ServeProcess ours = start_serve(map_, {"--threads", "2"});
  ASSERT_GT(ours.port, 0);
  const long ours_faults = faults_after_two_queries(ours);
  EXPECT_EQ(stop_serve(ours), 0);
  setenv("MALLOC_ARENA_MAX", "8", 1);
  const ServeProcess glibcs = start_serve(map_, {"--threads", "2"});
  unsetenv("MALLOC_ARENA_MAX");
  ASSERT_GT(glibcs.port, 0);
  const long glibcs_faults = faults_after_two_queries(glibcs);
  EXPECT_EQ(stop_serve(glibcs), 0);
  std::printf("minor faults of queries 3-6: one arena %ld, per-thread arenas %ld\n", ours_faults, glibcs_faults);
  EXPECT_LT(4 * ours_faults, glibcs_faults);
}

// main() re-executes the program with glibc's malloc asking for huge pages where the kernel
// grants them on request (apps/obscura/malloc_tuning.h); the same process, so its pid.
TEST_F(ServeCliTest, MallocAsksForHugePagesWhereTheKernelGrantsThemOnRequest) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "sanitizer builds keep their own allocator";
#endif
  std::ifstream mode("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string line;
  if (!std::getline(mode, line) || line.find("[madvise]") == std::string::npos) {
    GTEST_SKIP() << "transparent huge pages are not in madvise mode here: " << line;
  }
  std::ifstream environment("/proc/" + std::to_string(server_.pid) + "/environ", std::ios::binary);
  std::string entry, tunables = "(unset)";
  while (std::getline(environment, entry, '\0')) {
    if (entry.rfind("GLIBC_TUNABLES=", 0) == 0) tunables = entry.substr(entry.find('=') + 1);
  }
  const char* own = std::getenv("GLIBC_TUNABLES");
  EXPECT_EQ(tunables, own != nullptr ? std::string(own) : "glibc.malloc.hugetlb=1");
}

// `serve --tls-cert --tls-key` and `client --ca-file` over https on loopback; without the
// CA the client refuses the self-signed certificate with a reason.
TEST_F(ServeCliTest, ClientLocalizesOverHttpsAndRefusesAnUntrustedCertificate) {
  const testing::TlsFiles files = testing::make_self_signed_certificate(testing::temp_dir("serve_cli_tls"), "127.0.0.1");
  const ServeProcess serve =
      start_serve(map_, {"--tls-cert", files.certificate.string(), "--tls-key", files.key.string()});
  ASSERT_GT(serve.port, 0) << "obscura serve with TLS did not start";
  const std::string name = "0005.jpg";
  const std::string command = testing::shell_quote(testing::cli_path()) + " --quiet --models-dir " +
                              testing::shell_quote(testing::shared_models_dir()) + " client localize --server https://127.0.0.1:" +
                              std::to_string(serve.port) + " --image " + testing::shell_quote(scene().image(name)) +
                              " --camera " + testing::shell_quote(scene().camera(name).to_string());
  const testing::CommandResult with_ca =
      testing::run_command(command + " --ca-file " + testing::shell_quote(files.certificate) + " 2>&1");
  EXPECT_EQ(with_ca.exit_code, 0) << with_ca.output;
  EXPECT_EQ(with_ca.output.rfind(name + " ", 0), 0u) << with_ca.output;  // `name qw qx qy qz tx ty tz`
  const testing::CommandResult without_ca = testing::run_command(command + " 2>&1");
  EXPECT_EQ(without_ca.exit_code, 1) << without_ca.output;
  EXPECT_NE(without_ca.output.find("not trusted"), std::string::npos) << without_ca.output;
  EXPECT_EQ(stop_serve(serve), 0);
}

}  // namespace
}  // namespace obscura
