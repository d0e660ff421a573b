#include "obscura/eval/true_matches.h"

#include <fmt/format.h>

#include "obscura/features/epipolar_error.h"

namespace obscura {
namespace {

// Cyclic shifts of the pairing averaged for the chance level: enough to steady it, few
// enough to cost nothing beside matching.
constexpr int kChancePairings = 4;

int count_within(const EpipolarError& geometry, const InlierMatches& matches, size_t shift, double max_px) {
  int count = 0;
  const size_t n = matches.size();
  for (size_t i = 0; i < n; ++i) {
    const std::optional<double> distance = geometry.sampson_distance(matches[i].first, matches[(i + shift) % n].second);
    if (distance && *distance <= max_px) ++count;
  }
  return count;
}

}  // namespace

std::optional<TrueMatches> true_matches(const Camera& query_camera, const Rigid3d& query_truth,
                                        const Camera& reference_camera, const Rigid3d& reference_truth,
                                        const InlierMatches& matches, double max_px) {
  if (center_distance(query_truth, reference_truth) < 1e-9) return std::nullopt;
  const EpipolarError geometry(query_camera, query_truth, reference_camera, reference_truth);
  TrueMatches result;
  result.agreeing = count_within(geometry, matches, 0, max_px);
  const size_t n = matches.size();
  if (n < 2) return result;
  for (int k = 1; k <= kChancePairings; ++k) {
    // Shifts spread over the matches: at least 1 and, as k <= kChancePairings, below n.
    const size_t shift = std::max<size_t>(1, k * n / (kChancePairings + 1));
    result.by_chance += count_within(geometry, matches, shift, max_px);
  }
  result.by_chance /= kChancePairings;
  return result;
}

std::optional<double> best_reference_beyond_chance(const nlohmann::json& query_details) {
  if (!query_details.is_object() || !query_details.contains("references")) return std::nullopt;
  std::optional<double> best;
  for (const nlohmann::json& reference : query_details["references"]) {
    if (!reference.contains("true_matches") || !reference.contains("chance_matches")) continue;
    const double beyond = reference["true_matches"].get<double>() - reference["chance_matches"].get<double>();
    if (!best || beyond > *best) best = beyond;
  }
  return best;
}

nlohmann::json matching_summary(const std::vector<QueryOutcome>& outcomes, const std::vector<nlohmann::json>& details,
                                const std::vector<RecallThreshold>& thresholds, int min_inliers, double max_px) {
  int judged = 0;
  nlohmann::json failures = nlohmann::json::array();
  // Per threshold: localized within it, among the failures and among the rest; and the
  // rest not localized whose pose the track check rejected within it.
  std::vector<int> failures_localized(thresholds.size(), 0), matchable_localized(thresholds.size(), 0),
      matchable_rejected(thresholds.size(), 0);
  for (size_t i = 0; i < outcomes.size() && i < details.size(); ++i) {
    const std::optional<double> best = best_reference_beyond_chance(details[i]);
    const bool judged_query = details[i].is_object() && details[i].contains("true_matches");
    if (!judged_query) continue;
    ++judged;
    const bool failure = !best || *best < min_inliers;
    if (failure) failures.push_back(outcomes[i].name);
    const nlohmann::json rejected = details[i].value("rejected_pose_error", nlohmann::json());
    for (size_t t = 0; t < thresholds.size(); ++t) {
      if (outcomes[i].position_error_m <= thresholds[t].position_m &&
          outcomes[i].orientation_error_deg <= thresholds[t].orientation_deg) {
        ++(failure ? failures_localized : matchable_localized)[t];
      }
      if (!failure && !outcomes[i].localized && rejected.is_object() &&
          rejected["position_error_m"].get<double>() <= thresholds[t].position_m &&
          rejected["orientation_error_deg"].get<double>() <= thresholds[t].orientation_deg) {
        ++matchable_rejected[t];
      }
    }
  }
  if (judged == 0) return nullptr;
  const auto by_threshold = [&](const std::vector<int>& counts) {
    nlohmann::json json = nlohmann::json::object();
    for (size_t t = 0; t < thresholds.size(); ++t) json[thresholds[t].key()] = counts[t];
    return json;
  };
  return {{"max_epipolar_error_px", max_px},
          {"min_inliers", min_inliers},
          {"queries", judged},
          {"matching_failures", failures},
          {"matchable_share", static_cast<double>(judged - static_cast<int>(failures.size())) / judged},
          {"matchable_localized", by_threshold(matchable_localized)},
          {"matchable_rejected", by_threshold(matchable_rejected)},
          {"failures_localized", by_threshold(failures_localized)}};
}

std::optional<ReportTable> matching_table(const nlohmann::json& summary) {
  if (!summary.is_object()) return std::nullopt;
  const int queries = summary["queries"].get<int>();
  const int failures = static_cast<int>(summary["matching_failures"].size());
  ReportTable table;
  table.title = fmt::format(
      "Matching judged by the true poses: matches with the best reference that agree within {} px beyond chance",
      summary["max_epipolar_error_px"].get<double>());
  table.header = {"queries", "count"};
  table.rows = {{fmt::format("with at least {} (the inliers a pose needs)", summary["min_inliers"].get<int>()),
                 fmt::format("{} / {}", queries - failures, queries)},
                {"with fewer: matching failures", fmt::format("{} / {}", failures, queries)}};
  for (const auto& [key, count] : summary["matchable_localized"].items()) {
    table.rows.push_back({fmt::format("matchable, localized within {}", key),
                          fmt::format("{} / {}", count.get<int>(), queries - failures)});
  }
  for (const auto& [key, count] : summary["matchable_rejected"].items()) {
    table.rows.push_back({fmt::format("matchable, not localized: the track check rejected a pose within {}", key),
                          fmt::format("{}", count.get<int>())});
  }
  for (const auto& [key, count] : summary["failures_localized"].items()) {
    table.rows.push_back({fmt::format("failures localized within {} anyway", key), fmt::format("{}", count.get<int>())});
  }
  return table;
}

}  // namespace obscura
