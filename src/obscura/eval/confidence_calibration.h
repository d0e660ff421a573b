#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "obscura/eval/accuracy.h"

namespace obscura {

// How well a per-query confidence ranks the queries: with the queries ordered most
// confident first (ties in name order), the recall at each threshold among the first k,
// for k = 1..n. A score users can act on has recall falling as k grows; a score that says
// nothing has it flat.
struct ConfidenceCurve {
  std::vector<RecallThreshold> thresholds;
  std::vector<double> kept_share;                 // k / n
  std::vector<double> min_confidence;             // the k-th query's confidence
  std::vector<std::vector<double>> recall;        // [threshold][k - 1]
};

// `confidences[i]` belongs to `outcomes[i]` (0 for a query not localized).
ConfidenceCurve confidence_curve(const std::vector<QueryOutcome>& outcomes, const std::vector<double>& confidences,
                                 const std::vector<RecallThreshold>& thresholds);

// Recall at each threshold among the ceil(share · n) most confident queries.
std::vector<double> recall_of_most_confident(const ConfidenceCurve& curve, double share);

// {"thresholds": [keys], "recall_of_most_confident_80": {key: recall}, "recall_all": {key:
// recall}, "curve": [{"kept_share", "min_confidence", "recall": {key: recall}}]}; null
// when there are no queries.
nlohmann::json confidence_calibration_json(const ConfidenceCurve& curve);

// Recall against the share of queries kept, one line per threshold, as inline SVG.
std::string confidence_curve_svg(const ConfidenceCurve& curve);

}  // namespace obscura
