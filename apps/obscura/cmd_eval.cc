// obscura eval: localize every query of a scene with known poses and measure accuracy.

#include <cstdio>

#include <fmt/format.h>

#include "commands.h"
#include "localize_options.h"
#include "obscura/eval/evaluation.h"
#include "obscura/eval/uncertainty_calibration.h"
#include "obscura/util/error.h"
#include "obscura/util/resources.h"
#include "progress.h"
#include "scheme_options.h"

namespace obscura::cli {
namespace {

struct EvalArgs {
  std::string images, model, map_model, map, protocol = "leave-one-out", obfuscation, query_obfuscation, features = "sift";
  std::string retrieval = "vlad", retrieval_source = "original", retrieval_features = "rootsift";
  std::string thresholds = "0.05,1;0.25,2;1,5", out, shard = "0/1";
  std::vector<std::string> settings, query_settings, feature_settings, retrieval_feature_settings, retrieval_settings;
  uint64_t seed = 0;
  int jobs = 1;
  int examples = 3;
  LocalizeArgs localize;
  ImportArgs imports;
};

void print_table(const EvaluationOutput& output, const std::string& out) {
  const AccuracySummary summary = output.summary();
  std::string header = fmt::format("{:<28} {:>9}", "scheme / solver", "localized");
  for (const RecallThreshold& t : summary.thresholds) header += fmt::format(" {:>13}", fmt::format("({}m,{}°)", t.position_m, t.orientation_deg));
  header += fmt::format(" {:>10} {:>10} {:>8}", "med. pos", "med. rot", "ms/query");
  const nlohmann::json& config = output.config;
  std::string label = config["obfuscation"].value("method", "?");
  if (config.contains("query_obfuscation") && config["query_obfuscation"] != config["obfuscation"]) {
    label += "<-" + config["query_obfuscation"].value("method", "?");
  }
  label += " / " + config["localize"].value("solver", "?");
  std::string row = fmt::format("{:<28} {:>4}/{:<4}", label, summary.localized, summary.queries);
  for (double recall : summary.recall) row += fmt::format(" {:>13.3f}", recall);
  auto error = [](double value, const char* unit) {
    return std::isfinite(value) ? fmt::format("{:.3f}{}", value, unit) : std::string("inf");
  };
  row += fmt::format(" {:>10} {:>10} {:>8.0f}", error(summary.median_position_error_m, "m"),
                     error(summary.median_orientation_error_deg, "°"), summary.mean_time_ms);
  std::printf("%s\n%s\n", header.c_str(), row.c_str());
  const nlohmann::json refinement = refinement_summary(output);
  if (!refinement.is_null()) {
    std::printf("--refine %s over the same queries (%d refined):\n", refinement.value("method", "?").c_str(),
                refinement.value("applied", 0));
    for (const char* side : {"without", "with"}) {
      const nlohmann::json& accuracy = refinement[side];
      std::string line = fmt::format("  {:<26} {:>4}/{:<4}", side, accuracy["localized"].get<int>(),
                                     accuracy["queries"].get<int>());
      for (const auto& [key, recall] : accuracy["recall"].items()) line += fmt::format(" {:>13.3f}", recall.get<double>());
      auto value = [](const nlohmann::json& v, const char* unit) {
        return v.is_number() ? fmt::format("{:.4f}{}", v.get<double>(), unit) : std::string("inf");
      };
      line += fmt::format(" {:>10} {:>10}", value(accuracy["median_position_error_m"], "m"),
                          value(accuracy["median_orientation_error_deg"], "°"));
      std::printf("%s\n", line.c_str());
    }
  }
  const nlohmann::json retrieval = retrieval_json(output);
  if (!retrieval.is_null()) {
    const int queries = retrieval["queries"].get<int>();
    std::printf("retrieval: nearest-centre reference first for %d/%d, in the top 3 for %d/%d, used for %d/%d\n",
                retrieval["nearest_in_top1"].get<int>(), queries, retrieval["nearest_in_top3"].get<int>(), queries,
                retrieval["nearest_retrieved"].get<int>(), queries);
  }
  const nlohmann::json matching = matching_json(output);
  if (!matching.is_null()) {
    const int queries = matching["queries"].get<int>();
    const int failures = static_cast<int>(matching["matching_failures"].size());
    const RecallThreshold finest = output.thresholds().front();
    const nlohmann::json& localized = matching["matchable_localized"][finest.key()];
    std::printf("matching: %d/%d queries have no reference with %d matches that agree with the true poses within "
                "%gpx beyond chance (no pose stage can be expected to localize them); of the other %d, %d are "
                "localized within (%gm,%g°)\n",
                failures, queries, matching["min_inliers"].get<int>(), matching["max_epipolar_error_px"].get<double>(),
                queries - failures, localized.get<int>(), finest.position_m, finest.orientation_deg);
  }
  const nlohmann::json uncertainty = uncertainty_json(output);
  if (!uncertainty.is_null()) {
    std::printf("uncertainty: the 95%% ellipsoids of %d poses' covariances hold %.0f%% of the true centres "
                "(calibrated: 95%%); median squared Mahalanobis distance %.2f (calibrated: %.2f)\n",
                uncertainty["poses"].get<int>(), 100 * uncertainty["within_95_ellipsoid"].get<double>(),
                uncertainty["median_mahalanobis2"].get<double>(), kChiSquare3Median);
  }
  const ConfidenceCurve confidence = confidence_curve_of(output);
  if (!confidence.kept_share.empty() && !confidence.thresholds.empty()) {
    const RecallThreshold& fine = confidence.thresholds[0];
    std::printf("confidence: recall (%gm,%g°) of the 80%% most confident %.3f (all queries %.3f)\n", fine.position_m,
                fine.orientation_deg, recall_of_most_confident(confidence, 0.8)[0],
                recall_of_most_confident(confidence, 1.0)[0]);
  }
  const nlohmann::json timings = stage_timings_json(output);
  if (!timings.is_null()) {
    std::string line = "median ms/query by stage:";
    for (const auto& [stage, ms] : timings["median_ms"].items()) line += fmt::format(" {} {:.0f},", stage, ms.get<double>());
    line.pop_back();
    std::printf("%s\n", line.c_str());
  }
  const nlohmann::json bandwidth = bandwidth_json(output);
  if (!bandwidth.is_null()) {
    std::string line = "bytes/query:";
    for (const auto& [encoding, bytes] : bandwidth["mean_query_bytes"].items()) {
      if (bytes.is_number()) line += fmt::format(" {} {:.0f},", encoding, bytes.get<double>());
    }
    const nlohmann::json& map = bandwidth["map_bytes_per_reference"];
    if (map.is_object()) {
      line += " map/reference:";
      for (const auto& [key, bytes] : map.items()) line += fmt::format(" {} {:.0f},", key, bytes.get<double>());
    }
    line += " 1000 features:";
    for (const auto& [name, cost] : bandwidth["features_1000"].items()) {
      line += fmt::format(" {} {},", name, cost["bytes"].get<int>());
    }
    line.pop_back();
    std::printf("%s\n", line.c_str());
  }
  std::printf("(%s/metrics.json, %s/report.html)\n", out.c_str(), out.c_str());
}

}  // namespace

void add_eval_command(CLI::App& app, const GlobalOptions& global) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* eval = app.add_subcommand(
      "eval",
      "Evaluate localization on a scene with ground-truth poses: build a map of obfuscated references, localize "
      "each query, write results.txt (hloc format), metrics.json, details.json and report.html to --out, and print "
      "the recall table. `eval merge` joins the outputs of --shard runs.");
  eval->require_subcommand(0, 1);
  eval->add_option("--images", args->images, "Folder of the scene's original photos (required)");
  eval->add_option("--model", args->model, "COLMAP model with ground-truth poses (required)");
  eval->add_option("--map-model", args->map_model,
                   "Reference poses and intrinsics for the map from this model instead of --model (an SfM model "
                   "aligned with `map align --out`); queries are still scored against --model");
  eval->add_option("--map", args->map,
                   "Map file shared between runs (default OUT/map.obscura): reused when built with the same "
                   "settings, built when absent, an error when built otherwise");
  eval->add_option("--protocol", args->protocol,
                   "leave-one-out (each image against all others) or list:QUERIES.txt (listed images are queries, "
                   "the rest the map)")
      ->capture_default_str();
  eval->add_option("--obfuscation", args->obfuscation, "Map obfuscation (required)");
  eval->add_option("--set", args->settings, "Map obfuscation parameter key=value");
  eval->add_option("--query-obfuscation", args->query_obfuscation,
                   "Query obfuscation when it differs from the map's (asymmetric setups)");
  eval->add_option("--query-set", args->query_settings, "Query obfuscation parameter key=value");
  eval->add_option("--features", args->features, "Local features (an extractor, or hloc:FEATURES.h5 for map and queries)")
      ->capture_default_str();
  eval->add_option("--feature-set", args->feature_settings, "Extractor option key=value");
  eval->add_option("--retrieval", args->retrieval, "vlad, none, or hloc:GLOBAL.h5 (imported global descriptors)")
      ->capture_default_str();
  eval->add_option("--retrieval-source", args->retrieval_source, "original or obfuscated")->capture_default_str();
  eval->add_option("--retrieval-features", args->retrieval_features, "Local features VLAD aggregates")
      ->capture_default_str();
  eval->add_option("--retrieval-feature-set", args->retrieval_feature_settings,
                   "Setting key=value of the retrieval features (the client computes them on its phone; default "
                   "max_size=640 for private schemes; max_size=1600 is the full size maps of them were built with before)");
  eval->add_option("--retrieval-set", args->retrieval_settings, "VLAD option key=value");
  eval->add_option("--thresholds", args->thresholds, "Recall thresholds 'metres,degrees;...'")->capture_default_str();
  eval->add_option("--seed", args->seed, "Seed for obfuscation and retrieval training")->capture_default_str();
  eval->add_option("-j,--jobs", args->jobs, "Images / queries processed in parallel")->capture_default_str();
  eval->add_option("--threads", args->localize.options.threads,
                   "Threads each query uses, beside --jobs (the poses are the same for any count)")
      ->capture_default_str();
  eval->add_option("--shard", args->shard, "Evaluate only shard I/N of the queries (join with `eval merge`)")
      ->capture_default_str();
  eval->add_option("--examples", args->examples, "Queries drawn with their inlier matches in report.html")
      ->capture_default_str();
  eval->add_option("--out", args->out, "Output folder (required)");
  add_localize_options(eval, &args->localize);
  add_import_options(eval, &args->imports);

  auto merge_out = std::make_shared<std::string>();
  auto merge_inputs = std::make_shared<std::vector<std::string>>();
  CLI::App* merge = eval->add_subcommand("merge", "Join the output folders of `eval --shard I/N` runs");
  merge->add_option("--out", *merge_out, "Output folder for the joined results")->required();
  merge->add_option("shards", *merge_inputs, "Shard output folders")->required();
  merge->callback([merge_out, merge_inputs] {
    std::vector<EvaluationOutput> shards;
    for (const std::string& dir : *merge_inputs) shards.push_back(read_evaluation(dir));
    const EvaluationOutput merged = merge_evaluations(shards);
    write_evaluation_folder(*merge_out, merged);
    print_table(merged, *merge_out);
  });

  eval->callback([eval, merge, args, &global] {
    if (merge->parsed()) return;
    for (const auto& [value, name] : {std::pair{&args->images, "--images"}, {&args->model, "--model"},
                                      {&args->obfuscation, "--obfuscation"}, {&args->out, "--out"}}) {
      if (value->empty()) fail("eval: {} is required", name);
    }
    EvaluationOptions options;
    options.images_dir = args->images;
    options.model_dir = args->model;
    options.map_model_dir = args->map_model;
    options.map_path = args->map;
    options.protocol = EvaluationProtocol::parse(args->protocol, "--protocol");
    options.map_obfuscation = scheme_from_options(args->obfuscation, args->settings, "--set");
    if (!args->query_obfuscation.empty() || !args->query_settings.empty()) {
      options.query_obfuscation = scheme_from_options(
          args->query_obfuscation.empty() ? args->obfuscation : args->query_obfuscation, args->query_settings,
          "--query-set");
    }
    options.features = feature_config_from_options(args->features, args->feature_settings);
    options.retrieval = retrieval_config_from_options(options.map_obfuscation, args->retrieval, args->retrieval_source,
                                                      args->retrieval_features, args->retrieval_feature_settings,
                                                      args->retrieval_settings);
    options.localize = localize_options_from(args->localize);
    options.imports = query_imports_from(args->features, args->retrieval, args->imports);
    options.thresholds = args->thresholds;
    options.seed = args->seed;
    options.jobs = args->jobs;
    options.shard = Shard::parse(args->shard);
    options.models_dir = models_dir(global.models_dir);
    options.report_examples = args->examples;
    Progress map_progress("map  ", 0, global.quiet);
    Progress query_progress("query", 0, global.quiet);
    EvaluationProgress progress;
    progress.map = [&](size_t done, size_t total) {
      map_progress.report(done, total);
    };
    progress.queries = [&](size_t done, size_t total) {
      query_progress.report(done, total);
    };
    const EvaluationOutput output = run_evaluation(options, args->out, progress);
    print_table(output, args->out);
  });
}

}  // namespace obscura::cli
