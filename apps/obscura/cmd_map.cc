// obscura map build | info | check | merge: the server-side map of posed obfuscated references
// (map sfm | align live in cmd_map_sfm.cc).

#include <cstdio>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "obscura/eval/map_matchability.h"
#include "obscura/map/hloc_export.h"
#include "obscura/map/loaded_map.h"
#include "obscura/map/map_builder.h"
#include "obscura/map/map_database.h"
#include "obscura/util/resources.h"
#include "progress.h"
#include "scheme_options.h"

namespace obscura::cli {
namespace {

struct MapBuildArgs {
  std::string images, model, obfuscation = "original", features = "sift", retrieval = "vlad";
  std::string retrieval_source = "original", retrieval_features = "rootsift", out, image_format = "auto", shard = "0/1";
  std::vector<std::string> settings, feature_settings, retrieval_feature_settings, retrieval_settings;
  uint64_t seed = 0;
  int jobs = 1;
};

void print_info(const std::string& path, bool json) {
  MapDatabase map = MapDatabase::open(path);
  const MapMetadata metadata = map.read_metadata();
  const MapDatabase::Sizes sizes = map.sizes();
  const int64_t references = map.count_references();
  if (json) {
    std::printf("%s\n", nlohmann::json({{"state", map_state_name(metadata.state)},
                                        {"references", references},
                                        {"obfuscation", metadata.obfuscation},
                                        {"features", metadata.features},
                                        {"retrieval", metadata.retrieval},
                                        {"seed", metadata.seed},
                                        {"obscura_version", metadata.obscura_version},
                                        {"created_at", metadata.created_at},
                                        {"bytes",
                                         {{"images", sizes.images},
                                          {"features", sizes.features},
                                          {"labels", sizes.labels},
                                          {"retrieval", sizes.blobs}}}})
                                .dump(2)
                                .c_str());
    return;
  }
  const double per = references ? 1.0 / static_cast<double>(references) : 0.0;
  std::printf("map          %s (%s)\n", path.c_str(), map_state_name(metadata.state).c_str());
  std::printf("references   %lld\n", static_cast<long long>(references));
  std::printf("obfuscation  %s\n", metadata.obfuscation.dump().c_str());
  std::printf("features     %s\n", metadata.features.dump().c_str());
  std::printf("retrieval    %s\n", metadata.retrieval.dump().c_str());
  std::printf("created      %s by obscura %s, seed %llu\n", metadata.created_at.c_str(),
              metadata.obscura_version.c_str(), static_cast<unsigned long long>(metadata.seed));
  std::printf("bytes/ref    images %.0f, features %.0f, labels %.0f; retrieval total %lld\n", sizes.images * per,
              sizes.features * per, sizes.labels * per, static_cast<long long>(sizes.blobs));
}

}  // namespace

void add_map_command(CLI::App& app, const GlobalOptions& global) {
  CLI::App* map = app.add_subcommand("map", "Build and inspect maps (posed obfuscated reference images)");
  map->require_subcommand(1);

  auto args = std::make_shared<MapBuildArgs>();
  CLI::App* build = map->add_subcommand(
      "build",
      "Obfuscate the reference photos of a COLMAP model and store them with their poses, cached local features and "
      "global descriptors in one SQLite map file. Never stores an original photo. An interrupted build resumes.");
  build->add_option("--images", args->images, "Folder of the original reference photos")->required();
  build->add_option("--model", args->model, "COLMAP model (cameras, images) with their poses")->required();
  build->add_option("--obfuscation", args->obfuscation, "Obfuscation method (see obscura obfuscate --list)")
      ->capture_default_str();
  build->add_option("--set", args->settings, "Obfuscation parameter key=value (repeatable)");
  build->add_option("--features", args->features,
                    "Local features: sift, rootsift, akaze, orb, xfeat, or hloc:FEATURES.h5 (imported, by image name; "
                    "computed on the images as --obfuscation makes them)")
      ->capture_default_str();
  build->add_option("--feature-set", args->feature_settings, "Extractor option key=value (repeatable)");
  build->add_option("--retrieval", args->retrieval,
                    "Global descriptors: vlad, none, or hloc:GLOBAL.h5 (none in the map: queries are shortlisted "
                    "from that file, given again to localize / eval)")
      ->capture_default_str();
  build->add_option("--retrieval-source", args->retrieval_source,
                    "Images retrieval describes: original (client side, as in the paper) or obfuscated")
      ->capture_default_str();
  build->add_option("--retrieval-features", args->retrieval_features, "Local features VLAD aggregates")
      ->capture_default_str();
  build->add_option("--retrieval-feature-set", args->retrieval_feature_settings,
                    "Setting key=value of the retrieval features (the client computes them on its phone; default "
                    "max_size=640 for private schemes; max_size=1600 is the full size maps of them were built with before)");
  build->add_option("--retrieval-set", args->retrieval_settings, "VLAD option key=value (clusters, pca, ...)");
  build->add_option("--image-format", args->image_format, "Storage of obfuscated images: auto, jpg, png, bilevel-png, pbm-zst")
      ->capture_default_str();
  build->add_option("--seed", args->seed, "Seed for random segment colours and retrieval training")->capture_default_str();
  build->add_option("-j,--jobs", args->jobs, "Images processed in parallel")->capture_default_str();
  build->add_option("--shard", args->shard, "Build only shard I/N of the references (join with `map merge`)")
      ->capture_default_str();
  build->add_option("--out", args->out, "Map file to write")->required();
  build->callback([args, &global] {
    MapBuildOptions options;
    options.images_dir = args->images;
    options.model_dir = args->model;
    options.obfuscation = scheme_from_options(args->obfuscation, args->settings, "--set");
    options.features = feature_config_from_options(args->features, args->feature_settings);
    options.retrieval = retrieval_config_from_options(options.obfuscation, args->retrieval, args->retrieval_source,
                                                      args->retrieval_features, args->retrieval_feature_settings,
                                                      args->retrieval_settings);
    options.image_format = args->image_format;
    options.seed = args->seed;
    options.jobs = args->jobs;
    options.shard = Shard::parse(args->shard);
    options.models_dir = models_dir(global.models_dir);
    Progress progress("map build", 0, global.quiet);
    const MapBuildSummary summary = build_map(options, args->out, [&](size_t done, size_t total) {
      progress.set_total(total);
      progress.update(done);
    });
    progress.finish();
    if (summary.added_with_hidden > 0) {
      std::printf("content hidden on purpose in %d of the %d references added, %.1f %% of an image on average\n",
                  summary.added_with_hidden, summary.added, 100.0 * summary.added_mean_hidden_share);
    }
    if (summary.complete) {
      std::printf("map %s: %d references (%d added, %d resumed)\n", args->out.c_str(), summary.references,
                  summary.added, summary.resumed);
    } else {
      std::printf("shard %s: %d references (%d added, %d resumed); join the shards with `obscura map merge`\n",
                  partial_map_path(args->out, options.shard).c_str(), summary.references, summary.added,
                  summary.resumed);
    }
  });

  auto info_path = std::make_shared<std::string>();
  auto info_json = std::make_shared<bool>(false);
  CLI::App* info = map->add_subcommand("info", "Summarize a map: scheme, references, sizes");
  info->add_option("map", *info_path, "Map file")->required();
  info->add_flag("--json", *info_json, "Print JSON");
  info->callback([info_path, info_json] { print_info(*info_path, *info_json); });

  auto check_path = std::make_shared<std::string>();
  auto check_json = std::make_shared<bool>(false);
  auto check_options = std::make_shared<MapMatchabilityOptions>();
  CLI::App* check = map->add_subcommand(
      "check",
      "Forecast where queries will fail: match every reference with its nearest references (by centre) as a query "
      "is matched, and count the matches that agree with their known poses beyond chance. A reference whose "
      "neighbours hold fewer than the localizer's min_inliers such matches marks a place where a query is a "
      "matching failure for any pose stage (another obfuscation or granularity may match there). Prints a summary, "
      "or JSON with --json.");
  check->add_option("map", *check_path, "Map file")->required();
  check->add_option("--neighbours", check_options->neighbours, "Nearest references each reference is matched with")
      ->capture_default_str();
  check->add_option("--threads", check_options->threads, "Pairs matched in parallel")->capture_default_str();
  check->add_flag("--json", *check_json, "Print JSON");
  check->callback([check_path, check_json, check_options, &global] {
    const LoadedMap loaded(*check_path, models_dir(global.models_dir));
    Progress progress("map check", 0, global.quiet);
    const MapMatchability result = map_matchability(loaded, LocalizeOptions{}, *check_options,
                                                    [&](size_t done, size_t total) { progress.report(done, total); });
    progress.finish();
    if (*check_json) {
      std::printf("%s\n", map_matchability_json(result).dump(2).c_str());
      return;
    }
    std::printf("map %s: %d of %zu references matchable (%.2f): a neighbour holds %d or more matches that agree "
                "with the known poses within %.3g px beyond chance\n",
                check_path->c_str(), result.matchable(), result.references.size(), result.matchable_share(),
                result.min_inliers, result.max_epipolar_error_px);
    for (const ReferenceMatchability& reference : result.references) {
      if (reference.matchable) continue;
      if (reference.neighbours.empty()) {
        std::printf("  unmatchable: %s (no other reference at another centre)\n", reference.name.c_str());
        continue;
      }
      std::printf("  unmatchable: %s (best neighbour %.1f beyond chance)\n", reference.name.c_str(),
                  reference.best_beyond_chance);
    }
  });

  auto merge_out = std::make_shared<std::string>();
  auto merge_inputs = std::make_shared<std::vector<std::string>>();
  CLI::App* merge = map->add_subcommand("merge", "Join the shard files of a sharded `map build` into one map");
  merge->add_option("--out", *merge_out, "Map file to write")->required();
  merge->add_option("shards", *merge_inputs, "Shard files (MAP.shard-I-of-N)")->required();
  merge->callback([merge_out, merge_inputs] {
    std::vector<std::filesystem::path> shards(merge_inputs->begin(), merge_inputs->end());
    const MapBuildSummary summary = merge_map_shards(shards, *merge_out);
    std::printf("map %s: %d references from %zu shards\n", merge_out->c_str(), summary.references, shards.size());
  });

  auto export_map = std::make_shared<std::string>();
  auto export_dir = std::make_shared<std::string>();
  auto export_options = std::make_shared<HlocExportOptions>();
  CLI::App* export_h5 = map->add_subcommand(
      "export-h5",
      "Write the map's references for hloc: DIR/features.h5 (descriptors L2-normalised, scales, oris, keypoint "
      "uncertainty), DIR/pairs.txt (each reference's retrieval shortlist) and DIR/matches.h5 (those pairs matched)");
  export_h5->add_option("map", *export_map, "Map file")->required();
  export_h5->add_option("dir", *export_dir, "Output folder")->required();
  export_h5->add_option("--pairs-per-reference", export_options->pairs_per_reference,
                        "Shortlist length per reference")
      ->capture_default_str();
  export_h5->callback([export_map, export_dir, export_options, &global] {
    const HlocExportSummary summary =
        export_map_for_hloc(*export_map, *export_dir, *export_options, models_dir(global.models_dir));
    std::printf("%s: features.h5 (%d images), pairs.txt (%d pairs), matches.h5 (%d pairs matched)\n",
                export_dir->c_str(), summary.images, summary.pairs, summary.matched);
  });

  add_map_sfm_commands(map, global);
}

}  // namespace obscura::cli
