#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "obscura/eval/evaluation_output.h"
#include "obscura/eval/report.h"
#include "obscura/localization/localizer.h"
#include "obscura/localization/query_imports.h"
#include "obscura/map/map_builder.h"
#include "obscura/map/map_config.h"
#include "obscura/obfuscation/scheme.h"
#include "obscura/util/shard.h"

namespace obscura {

// Which images are queries.
struct EvaluationProtocol {
  enum class Kind {
    kLeaveOneOut,  // every image is a query against a map of all the others
    kQueryList,    // the images named in query_list (one per line); the map holds the rest
  };
  Kind kind = Kind::kLeaveOneOut;
  std::filesystem::path query_list;

  // "leave-one-out" | "list:FILE"; throws naming `field` otherwise.
  static EvaluationProtocol parse(const std::string& text, const std::string& field = "protocol");
  std::string to_string() const;
};

struct EvaluationOptions {
  std::filesystem::path images_dir;
  std::filesystem::path model_dir;  // ground-truth poses and intrinsics
  // The map's reference poses and intrinsics from another model than the ground truth
  // (an SfM reconstruction of the obfuscated images aligned with `obscura map align`);
  // empty: the ground truth. Queries are still scored against `model_dir`.
  std::filesystem::path map_model_dir;
  // Where the map is kept; empty: `out_dir`/map.obscura. A map named here is shared between
  // runs (solvers, thresholds, shards after it exists): reused when it was built with the
  // same settings, built when absent, and never replaced: other settings are an error.
  std::filesystem::path map_path;
  EvaluationProtocol protocol;
  ObfuscationScheme map_obfuscation;
  std::optional<ObfuscationScheme> query_obfuscation;  // asymmetric setups
  FeatureConfig features;
  RetrievalConfig retrieval;
  LocalizeOptions localize;
  // The queries' hloc features, matches, pairs or global descriptors (with features
  // "hloc:FILE", usually the file the map's come from).
  QueryImportFiles imports;
  std::string thresholds = "0.05,1;0.25,2;1,5";
  uint64_t seed = 0;
  int jobs = 1;
  Shard shard;  // queries of this shard only; the map always holds every reference
  std::filesystem::path models_dir;
  int report_examples = 3;  // queries drawn with their inlier matches in report.html

  void check() const;
  nlohmann::json to_json() const;
};

struct EvaluationProgress {
  ProgressCallback map;
  ProgressCallback queries;
};

// Builds (or resumes) the map in `out_dir`/map.obscura (or `map_path`), localizes the queries, and writes
// results.txt, metrics.json, details.json and report.html into `out_dir`. Each query's
// details record what its obfuscated image costs to send ("query_bytes") and, with a
// pose refinement, its errors before the refinement ("unrefined_error").
EvaluationOutput run_evaluation(const EvaluationOptions& options, const std::filesystem::path& out_dir,
                                const EvaluationProgress& progress = {});

// write_evaluation and write_evaluation_report into `out_dir` as one unit
// (replace_folder_atomic): every file of the previous output or every file of this one.
void write_evaluation_folder(const std::filesystem::path& out_dir, const EvaluationOutput& output,
                             const std::vector<ReportFigure>& figures = {});

// report.html for an evaluation (also used after `eval merge`).
void write_evaluation_report(const std::filesystem::path& out_dir, const EvaluationOutput& output,
                             const std::vector<ReportFigure>& figures = {});

}  // namespace obscura
