// obscura client: the privacy-preserving side of the service. The photo is obfuscated
// and described here; only the obfuscated image and the descriptor are sent.

#include <cstdio>
#include <filesystem>
#include <random>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "obscura/io/image_codec.h"
#include "obscura/io/pose_file.h"
#include "obscura/service/api_key.h"
#include "obscura/service/client.h"
#include "obscura/service/load_generator.h"
#include "obscura/service/malformed_requests.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"
#include "obscura/util/resources.h"

namespace obscura::cli {
namespace {

struct ClientArgs {
  std::string server, image, camera, name, api_key_file, ca_file;
  bool allow_original = false;
  size_t max_response_bytes = ClientOptions().max_response_bytes;
  uint64_t seed = 0;
  std::string solver;
  int top_k = 0;
  uint64_t ransac_seed = 0;
  int timeout_s = 120;
  bool json = false;
  LoadTestOptions load;
  double malformed_fraction = 0;
  CLI::Option* top_k_option = nullptr;
  CLI::Option* ransac_seed_option = nullptr;
};

void add_common_options(CLI::App* command, ClientArgs* args) {
  command->add_option("--server", args->server, "Server URL, e.g. http://127.0.0.1:8080 or https://host:8443")->required();
  command->add_option("--image", args->image, "Query photo (stays on this machine)")->required();
  command->add_option("--camera", args->camera,
                      "Query intrinsics \"MODEL WIDTH HEIGHT PARAMS...\" (any COLMAP camera model, as in "
                      "cameras.txt)")
      ->required();
  command->add_option("--name", args->name, "Query name sent and printed (default: the image's file name)");
  command->add_option("--seed", args->seed, "Seed for obfuscations with random colours")->capture_default_str();
  command->add_option("--api-key-file", args->api_key_file, "File whose first line is the server's API key");
  command->add_option("--solver", args->solver, "e5p1 or lt (default: the server's)");
  args->top_k_option = command->add_option("--top-k", args->top_k, "References matched (default: the server's)");
  args->ransac_seed_option =
      command->add_option("--ransac-seed", args->ransac_seed, "Seed of the RANSAC sampler (default: the server's)");
  command->add_option("--timeout", args->timeout_s, "Seconds to wait for an answer")->capture_default_str();
  command->add_option("--ca-file", args->ca_file,
                      "https: PEM file of the CA(s) the server's certificate must chain to (default: the system's)");
  command->add_flag("--allow-original", args->allow_original,
                    "Send the photo unobfuscated when the server's map asks for originals (refused otherwise)");
  command->add_option("--max-response-bytes", args->max_response_bytes, "Longest answer read from the server")
      ->capture_default_str();
}

struct PreparedQuery {
  std::string name;
  Camera camera;
  EncodedQuery encoded;
  QueryOptions options;
};

PreparedQuery prepare(const ClientArgs& args, ServiceClient& client, const GlobalOptions& global) {
  PreparedQuery query;
  query.camera = Camera::parse(args.camera);
  query.name = args.name.empty() ? std::filesystem::path(args.image).filename().string() : args.name;
  if (!args.solver.empty()) query.options.solver = args.solver;
  if (args.top_k_option->count()) query.options.top_k = args.top_k;
  if (args.ransac_seed_option->count()) query.options.ransac_seed = args.ransac_seed;
  const QueryEncoder encoder = query_encoder_for(client, models_dir(global.models_dir), args.allow_original);
  const cv::Mat original = read_image(args.image);
  if (original.cols != query.camera.width || original.rows != query.camera.height) {
    fail("{} is {}x{} but --camera is {}x{}", args.image, original.cols, original.rows, query.camera.width,
         query.camera.height);
  }
  query.encoded = encoder.encode(original, query.name, args.seed);
  return query;
}

// What the client itself spent on the photo (the server's stages are in its answer).
nlohmann::json client_timings_json(const EncodedQuery::Timings& own) {
  return {{"obfuscate", own.obfuscate_ms}, {"descriptor", own.descriptor_ms}, {"total", own.total_ms}};
}

ClientOptions client_options(const ClientArgs& args) {
  ClientOptions options;
  options.timeout_s = args.timeout_s;
  options.ca_file = args.ca_file;
  options.max_response_bytes = args.max_response_bytes;
  if (!args.api_key_file.empty()) options.api_key = read_api_key_file(args.api_key_file);
  return options;
}

void add_localize_subcommand(CLI::App* client, const GlobalOptions& global) {
  auto args = std::make_shared<ClientArgs>();
  CLI::App* command = client->add_subcommand(
      "localize",
      "Localize one photo through a server: fetch the map's scheme (GET /v1/map), obfuscate the photo here, compute "
      "its global descriptor here, send only those. Prints `name qw qx qy qz tx ty tz` (world-to-camera) or JSON, "
      "and the bytes sent on stderr.\n"
      "Exit codes: 0 localized, 3 not localized (the reason is printed), 1 error, 2 bad command line.");
  add_common_options(command, args.get());
  command->add_flag("--json", args->json,
                    "Print the server's JSON answer with the bytes sent and the client's own time (client_ms)");
  command->callback([args, &global] {
    ServiceClient client(args->server, client_options(*args));
    const PreparedQuery query = prepare(*args, client, global);
    const ServiceReply reply = client.localize(query.encoded, query.name, query.camera, query.options);
    if (reply.status != 200) fail("server answered {}", describe_error(reply));
    const size_t descriptor_bytes = query.encoded.global_descriptor ? query.encoded.global_descriptor->size() * 4 : 0;
    if (args->json) {
      nlohmann::json json = reply.body;
      json["bytes_sent"] = {{"total", reply.bytes_sent},
                            {"image", query.encoded.image.size()},
                            {"image_format", image_format_name(query.encoded.format)},
                            {"global_descriptor", descriptor_bytes}};
      json["client_ms"] = client_timings_json(query.encoded.timings);
      std::printf("%s\n", json.dump(2).c_str());
    } else if (reply.body.value("localized", false)) {
      const nlohmann::json& pose = reply.body["pose"];
      Rigid3d cam_from_world;
      cam_from_world.rotation = Eigen::Quaterniond(pose["qvec"][0].get<double>(), pose["qvec"][1].get<double>(),
                                                   pose["qvec"][2].get<double>(), pose["qvec"][3].get<double>());
      cam_from_world.translation =
          Eigen::Vector3d(pose["tvec"][0].get<double>(), pose["tvec"][1].get<double>(), pose["tvec"][2].get<double>());
      std::printf("%s\n", format_pose_line({query.name, cam_from_world}).c_str());
    }
    if (!args->json && !global.quiet) {
      std::fprintf(stderr, "obscura client: sent %zu bytes (obfuscated image %zu bytes as %s, descriptor %zu bytes)\n",
                   reply.bytes_sent, query.encoded.image.size(),
                   std::string(image_format_name(query.encoded.format)).c_str(), descriptor_bytes);
    }
    if (!reply.body.value("localized", false)) {
      if (!args->json) {
        std::fprintf(stderr, "obscura: %s not localized: %s\n", query.name.c_str(),
                     reply.body.value("reason", "").c_str());
      }
      throw ExitWith{3};
    }
  });
}

void add_bench_subcommand(CLI::App* client, const GlobalOptions& global) {
  auto args = std::make_shared<ClientArgs>();
  CLI::App* command = client->add_subcommand(
      "bench",
      "Load-test a server: prepare one query as `client localize` does, then send it from --concurrency clients "
      "back to back for --duration seconds (with --malformed, a seeded share of hostile requests). Prints JSON: "
      "requests/s, latency p50/p90/p99/mean/max (ms) of the valid requests answered 200, statuses overall and by kind "
      "(0: no answer), errors = answers other than expected, and client_ms: the client's own time to prepare the "
      "query (obfuscation and descriptor, side by side).\n"
      "Exit codes: 0 no errors, 3 some requests failed, 1 error, 2 bad command line.");
  add_common_options(command, args.get());
  command->add_option("--concurrency", args->load.concurrency, "Clients sending at once")->capture_default_str();
  command->add_option("--duration", args->load.duration_s, "Seconds to send for")->capture_default_str();
  command
      ->add_option("--malformed", args->malformed_fraction,
                   "Fraction of requests sent malformed over raw sockets (http only): truncated, wrong scheme, "
                   "oversized, slow sender, compressed, no length, bad JSON, chunked; each is checked against the "
                   "status a correct server answers it with")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  command->add_flag("--overload-ok", args->load.overload_expected,
                    "Count 503 (overloaded) as an expected answer: a flood beyond the server's --queue");
  command->callback([args, &global] {
    args->load.check();
    const ClientOptions options = client_options(*args);
    PreparedQuery query;
    MapInfo map;
    {
      ServiceClient client(args->server, options);
      query = prepare(*args, client, global);
      map = client.map_info();
    }
    std::vector<RawRequest> malformed;
    if (args->malformed_fraction > 0) {
      malformed = malformed_requests(query.encoded, query.name, query.camera, read_file(args->image), map,
                                     options.api_key);
    }
    const LoadReport report = run_load_test(args->load, [&](int thread) {
      auto client = std::make_shared<ServiceClient>(args->server, options);
      auto random = std::make_shared<std::mt19937_64>(args->seed * 1'000'003 + static_cast<uint64_t>(thread));
      return [client, random, &query, &malformed, &args]() -> LoadSample {
        if (!malformed.empty() && std::uniform_real_distribution<double>(0, 1)(*random) < args->malformed_fraction) {
          const RawRequest& request = malformed[(*random)() % malformed.size()];
          LoadSample sample = send_raw_request(args->server, request, args->timeout_s);
          sample.kind = request.kind;
          sample.expected_status = request.expected_status;
          return sample;
        }
        const ServiceReply reply = client->localize(query.encoded, query.name, query.camera, query.options);
        return {reply.status, reply.seconds};
      };
    });
    nlohmann::json json = report.to_json();
    json["server"] = args->server;
    json["client_ms"] = client_timings_json(query.encoded.timings);
    json["bytes_per_request"] = query.encoded.image.size() +
                                (query.encoded.global_descriptor ? query.encoded.global_descriptor->size() * 4 : 0);
    std::printf("%s\n", json.dump(2).c_str());
    if (report.errors > 0) throw ExitWith{3};
  });
}

}  // namespace

void add_client_command(CLI::App& app, const GlobalOptions& global) {
  CLI::App* client = app.add_subcommand("client", "Talk to an `obscura serve` server; photos never leave this machine");
  client->require_subcommand(1);
  add_localize_subcommand(client, global);
  add_bench_subcommand(client, global);
}

}  // namespace obscura::cli
