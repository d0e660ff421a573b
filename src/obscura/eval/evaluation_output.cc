#include "obscura/eval/evaluation_output.h"

#include <algorithm>
#include <limits>
#include <map>
#include <set>

#include "obscura/eval/bandwidth.h"
#include "obscura/eval/retrieval_accuracy.h"
#include "obscura/eval/true_matches.h"
#include "obscura/eval/uncertainty_calibration.h"
#include "obscura/localization/localize_options.h"
#include "obscura/io/pose_file.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace fs = std::filesystem;

std::vector<RecallThreshold> EvaluationOutput::thresholds() const {
  if (!config.contains("thresholds") || !config["thresholds"].is_string()) {
    fail("evaluation config has no \"thresholds\" string");
  }
  return parse_thresholds(config["thresholds"].get<std::string>());
}

AccuracySummary EvaluationOutput::summary() const {
  std::vector<QueryOutcome> outcomes;
  for (const EvaluatedQuery& query : queries) outcomes.push_back(query.outcome);
  return summarize(outcomes, thresholds());
}

namespace {

nlohmann::json accuracy_json(const AccuracySummary& summary) {
  return {{"queries", summary.queries},
          {"localized", summary.localized},
          {"median_position_error_m", finite_or_null(summary.median_position_error_m)},
          {"median_orientation_error_deg", finite_or_null(summary.median_orientation_error_deg)},
          {"recall", recall_to_json(summary)}};
}

double error_or_infinity(const nlohmann::json& value) {
  return value.is_number() ? value.get<double>() : std::numeric_limits<double>::infinity();
}

}  // namespace

nlohmann::json refinement_summary(const EvaluationOutput& output) {
  // Over every query: one that was not localized (so not refined) counts alike on both sides.
  std::vector<QueryOutcome> with, without;
  std::string method;
  int applied = 0;
  bool any = false;
  for (const EvaluatedQuery& query : output.queries) {
    with.push_back(query.outcome);
    without.push_back(query.outcome);
    if (!query.details.is_object() || !query.details.contains("unrefined_error")) continue;
    any = true;
    const nlohmann::json& error = query.details["unrefined_error"];
    without.back().position_error_m = error_or_infinity(error.value("position_error_m", nlohmann::json()));
    without.back().orientation_error_deg = error_or_infinity(error.value("orientation_error_deg", nlohmann::json()));
    const nlohmann::json refinement = query.details.value("refinement", nlohmann::json::object());
    method = refinement.value("method", method);
    applied += refinement.value("applied", false);
  }
  if (!any) return nullptr;
  const std::vector<RecallThreshold> thresholds = output.thresholds();
  return {{"method", method},
          {"applied", applied},
          {"with", accuracy_json(summarize(with, thresholds))},
          {"without", accuracy_json(summarize(without, thresholds))}};
}

nlohmann::json metrics_json(const EvaluationOutput& output) {
  nlohmann::json metrics = accuracy_json(output.summary());
  nlohmann::json per_query = nlohmann::json::array();
  for (const EvaluatedQuery& query : output.queries) per_query.push_back(outcome_to_json(query.outcome));
  metrics["per_query"] = per_query;
  metrics["config"] = output.config;
  return metrics;
}

nlohmann::json bandwidth_json(const EvaluationOutput& output) {
  std::vector<nlohmann::json> details;
  for (const EvaluatedQuery& query : output.queries) details.push_back(query.details);
  return bandwidth_summary(details, output.map_bytes_per_reference);
}

nlohmann::json retrieval_json(const EvaluationOutput& output) {
  std::vector<nlohmann::json> details;
  for (const EvaluatedQuery& query : output.queries) details.push_back(query.details);
  return retrieval_accuracy(details);
}

nlohmann::json matching_json(const EvaluationOutput& output) {
  std::vector<QueryOutcome> outcomes;
  std::vector<nlohmann::json> details;
  for (const EvaluatedQuery& query : output.queries) {
    outcomes.push_back(query.outcome);
    details.push_back(query.details);
  }
  const nlohmann::json localize = output.config.value("localize", nlohmann::json::object());
  const LocalizeOptions defaults;
  return matching_summary(outcomes, details, output.thresholds(), localize.value("min_inliers", defaults.min_inliers),
                          localize.value("max_epipolar_error_px", defaults.max_epipolar_error_px));
}

nlohmann::json uncertainty_json(const EvaluationOutput& output) {
  std::vector<nlohmann::json> details;
  for (const EvaluatedQuery& query : output.queries) details.push_back(query.details);
  return uncertainty_calibration(details);
}

ConfidenceCurve confidence_curve_of(const EvaluationOutput& output) {
  std::vector<QueryOutcome> outcomes;
  std::vector<double> confidences;
  for (const EvaluatedQuery& query : output.queries) {
    outcomes.push_back(query.outcome);
    confidences.push_back(query.details.is_object() ? query.details.value("confidence", 0.0) : 0.0);
  }
  return confidence_curve(outcomes, confidences, output.thresholds());
}

nlohmann::json stage_timings_json(const EvaluationOutput& output) {
  std::map<std::string, std::vector<double>> stages;
  int queries = 0;
  for (const EvaluatedQuery& query : output.queries) {
    if (!query.details.is_object() || !query.details.contains("timings_ms")) continue;
    ++queries;
    for (const auto& [stage, ms] : query.details["timings_ms"].items()) {
      if (ms.is_number()) stages[stage].push_back(ms.get<double>());
    }
  }
  if (queries == 0) return nullptr;
  nlohmann::json medians = nlohmann::json::object();
  for (auto& [stage, times] : stages) {
    const auto middle = times.begin() + times.size() / 2;
    std::nth_element(times.begin(), middle, times.end());
    double median = *middle;
    if (times.size() % 2 == 0) median = (median + *std::max_element(times.begin(), middle)) / 2;
    medians[stage] = median;
  }
  return {{"queries", queries}, {"median_ms", medians}};
}

void write_evaluation(const fs::path& dir, const EvaluationOutput& output) {
  fs::create_directories(dir);
  std::vector<NamedPose> poses;
  nlohmann::json details = nlohmann::json::array();
  for (const EvaluatedQuery& query : output.queries) {
    if (query.estimate) poses.push_back({query.outcome.name, *query.estimate});
    nlohmann::json entry = query.details.is_object() ? query.details : nlohmann::json::object();
    entry["name"] = query.outcome.name;
    entry["reason"] = query.reason;
    details.push_back(entry);
  }
  write_pose_file(dir / "results.txt", poses);
  write_file_atomic(dir / "metrics.json", metrics_json(output).dump(2) + "\n");
  write_file_atomic(dir / "details.json", details.dump(2) + "\n");
  // Extras beside metrics.json, whose keys stay exactly the documented ones.
  const nlohmann::json bandwidth = bandwidth_json(output);
  if (!bandwidth.is_null()) write_file_atomic(dir / "bandwidth.json", bandwidth.dump(2) + "\n");
  const nlohmann::json refinement = refinement_summary(output);
  if (!refinement.is_null()) write_file_atomic(dir / "refinement.json", refinement.dump(2) + "\n");
  const nlohmann::json retrieval = retrieval_json(output);
  if (!retrieval.is_null()) write_file_atomic(dir / "retrieval.json", retrieval.dump(2) + "\n");
  const nlohmann::json matching = matching_json(output);
  if (!matching.is_null()) write_file_atomic(dir / "matching.json", matching.dump(2) + "\n");
  const nlohmann::json uncertainty = uncertainty_json(output);
  if (!uncertainty.is_null()) write_file_atomic(dir / "uncertainty.json", uncertainty.dump(2) + "\n");
  const nlohmann::json confidence = confidence_calibration_json(confidence_curve_of(output));
  if (!confidence.is_null()) write_file_atomic(dir / "confidence.json", confidence.dump(2) + "\n");
  const nlohmann::json timings = stage_timings_json(output);
  if (!timings.is_null()) write_file_atomic(dir / "timings.json", timings.dump(2) + "\n");
}

std::vector<std::string> evaluation_file_names() {
  return {"results.txt", "metrics.json", "details.json", "bandwidth.json", "refinement.json", "retrieval.json",
          "confidence.json", "timings.json", "matching.json", "uncertainty.json"};
}

EvaluationOutput read_evaluation(const fs::path& dir) {
  nlohmann::json metrics, details;
  try {
    metrics = nlohmann::json::parse(read_file(dir / "metrics.json"));
    details = nlohmann::json::parse(read_file(dir / "details.json"));
  } catch (const nlohmann::json::exception& e) {
    fail("{}: not a valid evaluation output: {}", dir.string(), e.what());
  }
  std::map<std::string, Rigid3d> estimates;
  for (const NamedPose& pose : read_pose_file(dir / "results.txt")) estimates[pose.name] = pose.cam_from_world;
  std::map<std::string, nlohmann::json> details_by_name;
  for (const nlohmann::json& entry : details) details_by_name[entry.value("name", "")] = entry;

  EvaluationOutput output;
  try {
    output.config = metrics.at("config");
    if (fs::exists(dir / "bandwidth.json")) {
      output.map_bytes_per_reference =
          nlohmann::json::parse(read_file(dir / "bandwidth.json")).value("map_bytes_per_reference", nlohmann::json());
    }
    for (const nlohmann::json& entry : metrics.at("per_query")) {
      EvaluatedQuery query;
      query.outcome.name = entry.at("name").get<std::string>();
      query.outcome.localized = entry.at("localized").get<bool>();
      query.outcome.time_ms = entry.at("time_ms").get<double>();
      if (query.outcome.localized) {
        query.outcome.position_error_m = entry.at("position_error_m").get<double>();
        query.outcome.orientation_error_deg = entry.at("orientation_error_deg").get<double>();
        const auto estimate = estimates.find(query.outcome.name);
        if (estimate == estimates.end()) {
          fail("{}: query {} is localized in metrics.json but has no pose in results.txt", dir.string(),
               query.outcome.name);
        }
        query.estimate = estimate->second;
      }
      const auto detail = details_by_name.find(query.outcome.name);
      if (detail != details_by_name.end()) {
        query.details = detail->second;
        query.reason = detail->second.value("reason", "");
        query.details.erase("name");
        query.details.erase("reason");
      }
      output.queries.push_back(std::move(query));
    }
  } catch (const nlohmann::json::exception& e) {
    fail("{}/metrics.json: unexpected layout: {}", dir.string(), e.what());
  }
  return output;
}

EvaluationOutput merge_evaluations(const std::vector<EvaluationOutput>& shards) {
  if (shards.empty()) fail("eval merge: no shard outputs given");
  auto without_shard = [](nlohmann::json config) {
    config.erase("shard");
    return config;
  };
  EvaluationOutput merged;
  merged.config = without_shard(shards.front().config);
  merged.map_bytes_per_reference = shards.front().map_bytes_per_reference;
  std::set<std::string> seen;
  for (size_t i = 0; i < shards.size(); ++i) {
    if (without_shard(shards[i].config) != merged.config) {
      fail("eval merge: shard {} was run with another configuration than shard 0", i);
    }
    for (const EvaluatedQuery& query : shards[i].queries) {
      if (!seen.insert(query.outcome.name).second) fail("eval merge: query {} appears in two shards", query.outcome.name);
      merged.queries.push_back(query);
    }
  }
  std::sort(merged.queries.begin(), merged.queries.end(),
            [](const EvaluatedQuery& a, const EvaluatedQuery& b) { return a.outcome.name < b.outcome.name; });
  return merged;
}

}  // namespace obscura
