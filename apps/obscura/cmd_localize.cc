// obscura localize: one query photo, or hloc's list of queries, against a map.

#include <algorithm>
#include <cstdio>
#include <thread>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "localize_options.h"
#include "obscura/io/image_codec.h"
#include "obscura/io/pose_file.h"
#include "obscura/io/query_list.h"
#include "obscura/localization/batch_localization.h"
#include "obscura/localization/localization_json.h"
#include "obscura/localization/localizer.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"
#include "obscura/util/resources.h"
#include "obscura/util/stopwatch.h"
#include "progress.h"
#include "scheme_options.h"

namespace obscura::cli {
namespace {

struct LocalizeCommandArgs {
  std::string map, image, camera, name;
  std::string queries, images, out, details, fallback = "none", features, retrieval;
  bool already_obfuscated = false;
  uint64_t seed = 0;
  int jobs = 1;
  LocalizeArgs localize;
  ImportArgs imports;
};

// A combination of options that cannot work: exit code 2, like other command-line errors.
[[noreturn]] void usage_error(const std::string& message) { throw CLI::ValidationError("localize", message); }

void localize_one(const LocalizeCommandArgs& args, const Localizer& localizer, double load_ms,
                  const QueryImportFiles& files, const LocalizeOptions& options, bool json) {
  if (args.image.empty() || args.camera.empty()) usage_error("give --image and --camera, or --queries");
  QueryInput query;
  query.name = args.name.empty() ? std::filesystem::path(args.image).filename().string() : args.name;
  query.image = read_image(args.image);
  query.already_obfuscated = args.already_obfuscated;
  query.camera = Camera::parse(args.camera);
  query.seed = args.seed;
  QueryImports(files, localizer).add_to(&query, options);
  const LocalizationResult result = localizer.localize(query, options);
  if (json) {
    nlohmann::json out = localization_result_to_json(result);
    out["name"] = query.name;
    out["timings_ms"]["load"] = load_ms;
    std::printf("%s\n", out.dump(2).c_str());
  } else if (result.localized) {
    std::printf("%s\n", format_pose_line({query.name, result.cam_from_world}).c_str());
  } else {
    std::fprintf(stderr, "obscura: %s not localized: %s\n", query.name.c_str(), result.reason.c_str());
  }
  if (!result.localized) throw ExitWith{3};
}

void localize_list(const LocalizeCommandArgs& args, const std::vector<ListedQuery>& queries,
                   const Localizer& localizer, const BatchLocalizationOptions& options, bool quiet) {
  Progress progress("query", queries.size(), quiet);
  const std::vector<BatchQueryResult> results =
      localize_batch(localizer, queries, options, [&](size_t done, size_t total) { progress.report(done, total); });
  write_batch_poses(args.out, results);
  if (!args.details.empty()) write_file_atomic(args.details, batch_results_to_json(results).dump(2) + "\n");
  int localized = 0, fallback = 0;
  for (const BatchQueryResult& query : results) {
    localized += query.result.localized;
    fallback += !query.fallback_reference.empty();
    if (query.result.localized) continue;
    std::fprintf(stderr, "obscura: %s not localized: %s%s\n", query.name.c_str(), query.result.reason.c_str(),
                 query.fallback_reference.empty()
                     ? ""
                     : (" (wrote the pose of " + query.fallback_reference + ")").c_str());
  }
  std::printf("%zu queries: %d localized, %d with the top reference's pose, %zu without a pose (%s)\n",
              results.size(), localized, fallback, results.size() - localized - fallback, args.out.c_str());
}

}  // namespace

void add_localize_command(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<LocalizeCommandArgs>();
  CLI::App* command = app.add_subcommand(
      "localize",
      "Localize a query image against a map: obfuscate it with the map's scheme, retrieve, match, estimate the "
      "pose. One image (--image, --camera) prints `name qw qx qy qz tx ty tz` (world-to-camera) or JSON; a list "
      "(--queries, --images, --out) writes every pose to --out in that format, the map loaded once.\n"
      "Exit codes: 0 localized (a list: every query processed), 3 not localized (the reason is printed), "
      "1 error, 2 bad command line.");
  command->add_option("--map", args->map, "Map file (obscura map build)")->required();
  command->add_option("--image", args->image, "Query image");
  command->add_option("--camera", args->camera,
                      "Query intrinsics \"MODEL WIDTH HEIGHT PARAMS...\" (any COLMAP camera model, as in "
                      "cameras.txt)");
  command->add_option("--name", args->name, "Name printed with the pose (default: the image's file name)");
  command->add_option("--queries", args->queries,
                      "hloc's query list with intrinsics: one `name MODEL WIDTH HEIGHT PARAMS...` per line");
  command->add_option("--images", args->images, "Folder the names in --queries are relative to");
  command->add_option("--out", args->out, "With --queries: the poses file (hloc / visuallocalization.net format)");
  command->add_option("--json", args->details,
                      "One image: print JSON (pose, inliers per reference, per-stage timings, reason). With "
                      "--queries: write that JSON for every query to this file")
      ->expected(0, 1);
  command->add_option("-j,--jobs", args->jobs, "With --queries: queries localized in parallel")->capture_default_str();
  command->add_option("--fallback-pose", args->fallback,
                      "With --queries: none, or top-reference (write the top retrieved reference's pose for a "
                      "query that is not localized, as hloc does)")
      ->capture_default_str();
  command->add_option("--features", args->features,
                      "hloc:FEATURES.h5: the queries' features from that file (by query name), for a map built with "
                      "imported features of the same kind");
  command->add_option("--retrieval", args->retrieval,
                      "hloc:GLOBAL.h5: shortlist each query's references by these global descriptors instead of "
                      "the map's retrieval");
  add_import_options(command, &args->imports);
  command->add_flag("--already-obfuscated", args->already_obfuscated,
                    "The image is already obfuscated with the map's scheme");
  command->add_option("--seed", args->seed, "Seed for obfuscations with random colours")->capture_default_str();
  args->localize.options.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  command->add_option("--threads", args->localize.options.threads,
                      "Threads each query uses (default: the cores; the pose is the same for any count)")
      ->capture_default_str();
  add_localize_options(command, &args->localize);
  command->callback([command, args, &global] {
    const LocalizeOptions options = localize_options_from(args->localize);
    for (const auto& [value, name] : {std::pair{&args->features, "--features"}, {&args->retrieval, "--retrieval"}}) {
      if (!value->empty() && value->rfind("hloc:", 0) != 0) {
        usage_error(std::string(name) + " takes hloc:FILE here (the map decides its extractor and retrieval)");
      }
    }
    const QueryImportFiles imports = query_imports_from(args->features, args->retrieval, args->imports);
    LocalizerSetup setup;
    setup.models_dir = models_dir(global.models_dir);
    if (args->queries.empty()) {
      for (const char* batch_only : {"--images", "--out", "--fallback-pose"}) {
        if (command->count(batch_only) > 0) usage_error(std::string(batch_only) + " needs --queries");
      }
      const bool json = command->count("--json") > 0;
      if (json && !args->details.empty()) usage_error("--json FILE needs --queries (one image prints JSON)");
      Stopwatch load_clock;
      const Localizer localizer(args->map, setup);
      localize_one(*args, localizer, load_clock.total_ms(), imports, options, json);
      return;
    }
    if (!args->image.empty() || !args->camera.empty()) usage_error("give --image and --camera, or --queries");
    if (args->images.empty() || args->out.empty()) usage_error("--queries needs --images and --out");
    if (command->count("--json") > 0 && args->details.empty()) usage_error("--json with --queries needs a FILE");
    BatchLocalizationOptions batch;
    batch.images_dir = args->images;
    batch.localize = options;
    batch.fallback = parse_fallback_pose(args->fallback, "--fallback-pose");
    batch.already_obfuscated = args->already_obfuscated;
    batch.seed = args->seed;
    batch.jobs = args->jobs;
    batch.imports = imports;
    // Everything that can be wrong with the command is found before the map is loaded.
    const std::vector<ListedQuery> queries = read_query_list_with_intrinsics(args->queries);
    check_batch_queries(queries, batch);
    check_output_file(args->out, "--out");
    if (!args->details.empty()) check_output_file(args->details, "--json");
    localize_list(*args, queries, Localizer(args->map, setup), batch, global.quiet);
  });
}

}  // namespace obscura::cli
