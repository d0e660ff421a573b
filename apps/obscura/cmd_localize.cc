// obscura localize: one query photo against a map.

#include <algorithm>
#include <cstdio>
#include <thread>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "localize_options.h"
#include "obscura/io/image_codec.h"
#include "obscura/io/pose_file.h"
#include "obscura/localization/localization_json.h"
#include "obscura/localization/localizer.h"
#include "obscura/util/error.h"
#include "obscura/util/resources.h"
#include "obscura/util/stopwatch.h"

namespace obscura::cli {
namespace {

struct LocalizeCommandArgs {
  std::string map, image, camera, name;
  bool already_obfuscated = false;
  bool json = false;
  uint64_t seed = 0;
  LocalizeArgs localize;
};

}  // namespace

void add_localize_command(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<LocalizeCommandArgs>();
  CLI::App* command = app.add_subcommand(
      "localize",
      "Localize one query image against a map: obfuscate it with the map's scheme, retrieve, match, estimate the "
      "pose. Prints `name qw qx qy qz tx ty tz` (world-to-camera) or JSON.\n"
      "Exit codes: 0 localized, 3 not localized (the reason is printed), 1 error, 2 bad command line.");
  command->add_option("--map", args->map, "Map file (obscura map build)")->required();
  command->add_option("--image", args->image, "Query image")->required();
  command->add_option("--camera", args->camera,
                      "Query intrinsics \"MODEL WIDTH HEIGHT PARAMS...\" (COLMAP models SIMPLE_PINHOLE, PINHOLE, "
                      "SIMPLE_RADIAL, RADIAL, OPENCV)")
      ->required();
  command->add_option("--name", args->name, "Name printed with the pose (default: the image's file name)");
  command->add_flag("--already-obfuscated", args->already_obfuscated,
                    "The image is already obfuscated with the map's scheme");
  command->add_option("--seed", args->seed, "Seed for obfuscations with random colours")->capture_default_str();
  command->add_flag("--json", args->json, "Print JSON: pose, inliers per reference, per-stage timings (map loading included), reason");
  args->localize.options.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  command->add_option("--threads", args->localize.options.threads,
                      "Threads the query uses (default: the cores; the pose is the same for any count)")
      ->capture_default_str();
  add_localize_options(command, &args->localize);
  command->callback([args, &global] {
    const Camera camera = Camera::parse(args->camera);
    const LocalizeOptions options = localize_options_from(args->localize);
    LocalizerSetup setup;
    setup.models_dir = models_dir(global.models_dir);
    Stopwatch load_clock;
    const Localizer localizer(args->map, setup);
    const double load_ms = load_clock.total_ms();

    QueryInput query;
    query.name = args->name.empty() ? std::filesystem::path(args->image).filename().string() : args->name;
    query.image = read_image(args->image);
    query.already_obfuscated = args->already_obfuscated;
    query.camera = camera;
    query.seed = args->seed;
    const LocalizationResult result = localizer.localize(query, options);
    if (args->json) {
      nlohmann::json json = localization_result_to_json(result);
      json["name"] = query.name;
      json["timings_ms"]["load"] = load_ms;
      std::printf("%s\n", json.dump(2).c_str());
    } else if (result.localized) {
      std::printf("%s\n", format_pose_line({query.name, result.cam_from_world}).c_str());
    } else {
      std::fprintf(stderr, "obscura: %s not localized: %s\n", query.name.c_str(), result.reason.c_str());
    }
    if (!result.localized) throw ExitWith{3};
  });
}

}  // namespace obscura::cli
