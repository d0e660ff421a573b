#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "obscura/eval/report.h"
#include "obscura/geometry/rigid3d.h"

namespace obscura {

// A map reference with its ground-truth pose.
struct PosedName {
  std::string name;
  Rigid3d cam_from_world;
};

// Retrieval judged by geometry: the map reference whose true camera centre is nearest to
// the query's, and its 1-based rank in `retrieved` (0: not retrieved). Nothing when the
// map has no references.
struct NearestReference {
  std::string name;
  double distance = 0;  // between the centres, in the model's units
  int rank = 0;
};
std::optional<NearestReference> nearest_reference(const Rigid3d& query_cam_from_world,
                                                  const std::vector<PosedName>& references,
                                                  const std::vector<std::string>& retrieved);

// Over the queries' details that hold "nearest_reference_rank" (NearestReference::rank):
// {"queries", "nearest_in_top1", "nearest_in_top3", "nearest_retrieved" (counts) and
// "top1_rate", "top3_rate" (fractions)}. Null when no query has one.
nlohmann::json retrieval_accuracy(const std::vector<nlohmann::json>& query_details);

// The summary as a report table.
std::optional<ReportTable> retrieval_table(const nlohmann::json& summary);

}  // namespace obscura
