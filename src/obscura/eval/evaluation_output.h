#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "obscura/eval/accuracy.h"
#include "obscura/eval/confidence_calibration.h"
#include "obscura/geometry/rigid3d.h"

namespace obscura {

struct EvaluatedQuery {
  QueryOutcome outcome;
  std::optional<Rigid3d> estimate;  // world-to-camera, when localized
  std::string reason;               // why not localized
  nlohmann::json details;           // retrieved references, inliers, per-stage timings
};

struct EvaluationOutput {
  nlohmann::json config;  // must hold "thresholds" ("0.05,1;0.25,2;1,5")
  std::vector<EvaluatedQuery> queries;
  // {"images", "features", "labels", "retrieval"}: mean bytes per map reference (null if unknown).
  nlohmann::json map_bytes_per_reference;

  std::vector<RecallThreshold> thresholds() const;
  AccuracySummary summary() const;
};

// metrics.json with the keys queries, localized, median_position_error_m,
// median_orientation_error_deg, recall, per_query, config (infinite medians are null),
// and no others: tools that read it rely on exactly these.
nlohmann::json metrics_json(const EvaluationOutput& output);

// bandwidth_summary over the queries' details and the map's bytes per reference (null
// when the queries carry no sizes).
nlohmann::json bandwidth_json(const EvaluationOutput& output);

// Accuracy with and without the pose refinement over all queries, the unrefined errors
// taken from the details' "unrefined_error" (queries without one count alike on both
// sides): {"method", "applied", "with": {...}, "without": {...}}, each side as in
// metrics.json (queries, localized, medians, recall). Null when no query has one.
nlohmann::json refinement_summary(const EvaluationOutput& output);

// retrieval_accuracy (eval/retrieval_accuracy.h) over the queries' details.
nlohmann::json retrieval_json(const EvaluationOutput& output);

// matching_summary (eval/true_matches.h) over the queries' details, with the inlier
// threshold and count of the configuration's localizer (its defaults where absent).
nlohmann::json matching_json(const EvaluationOutput& output);

// uncertainty_calibration (eval/uncertainty_calibration.h) over the queries' details.
nlohmann::json uncertainty_json(const EvaluationOutput& output);

// The calibration of the queries' "confidence" (details; 0 where absent, as for a query
// not localized): confidence_calibration.h.
ConfidenceCurve confidence_curve_of(const EvaluationOutput& output);

// {"queries": N, "median_ms": {stage: median}}: the median of each stage's time over the
// queries' details ("timings_ms"), total included. Null when no query has timings.
nlohmann::json stage_timings_json(const EvaluationOutput& output);

// Writes DIR/results.txt (hloc format, localized queries only), DIR/metrics.json,
// DIR/details.json (per query: reason, retrieval, inliers, timings) and, when not null,
// DIR/bandwidth.json (bandwidth_json), DIR/refinement.json (refinement_summary) and
// DIR/retrieval.json (retrieval_json), DIR/matching.json (matching_json),
// DIR/uncertainty.json (uncertainty_json) and DIR/timings.json (stage_timings_json), each
// atomically.
void write_evaluation(const std::filesystem::path& dir, const EvaluationOutput& output);
// The names of every file write_evaluation may write.
std::vector<std::string> evaluation_file_names();
// Reads what write_evaluation wrote (for `obscura eval merge`).
EvaluationOutput read_evaluation(const std::filesystem::path& dir);

// Combines shard outputs: the configurations must agree apart from "shard"; a query in
// two shards is an error. Queries come back sorted by name.
EvaluationOutput merge_evaluations(const std::vector<EvaluationOutput>& shards);

}  // namespace obscura
