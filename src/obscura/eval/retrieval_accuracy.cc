#include "obscura/eval/retrieval_accuracy.h"

#include <algorithm>

#include <fmt/format.h>

namespace obscura {

std::optional<NearestReference> nearest_reference(const Rigid3d& query_cam_from_world,
                                                  const std::vector<PosedName>& references,
                                                  const std::vector<std::string>& retrieved) {
  std::optional<NearestReference> nearest;
  for (const PosedName& reference : references) {
    const double distance = center_distance(reference.cam_from_world, query_cam_from_world);
    if (!nearest || distance < nearest->distance) nearest = NearestReference{reference.name, distance, 0};
  }
  if (!nearest) return std::nullopt;
  const auto it = std::find(retrieved.begin(), retrieved.end(), nearest->name);
  if (it != retrieved.end()) nearest->rank = static_cast<int>(it - retrieved.begin()) + 1;
  return nearest;
}

nlohmann::json retrieval_accuracy(const std::vector<nlohmann::json>& query_details) {
  int queries = 0, top1 = 0, top3 = 0, retrieved = 0;
  for (const nlohmann::json& details : query_details) {
    if (!details.is_object() || !details.contains("nearest_reference_rank")) continue;
    const int rank = details["nearest_reference_rank"].get<int>();
    ++queries;
    top1 += rank == 1;
    top3 += rank >= 1 && rank <= 3;
    retrieved += rank >= 1;
  }
  if (queries == 0) return nullptr;
  return {{"queries", queries},
          {"nearest_in_top1", top1},
          {"nearest_in_top3", top3},
          {"nearest_retrieved", retrieved},
          {"top1_rate", static_cast<double>(top1) / queries},
          {"top3_rate", static_cast<double>(top3) / queries}};
}

std::optional<ReportTable> retrieval_table(const nlohmann::json& summary) {
  if (!summary.is_object()) return std::nullopt;
  const int queries = summary["queries"].get<int>();
  const auto row = [&](const std::string& label, const char* key) {
    const int count = summary[key].get<int>();
    return std::vector<std::string>{label, fmt::format("{} / {} ({:.0f} %)", count, queries, 100.0 * count / queries)};
  };
  ReportTable table;
  table.title = "Retrieval: the reference with the nearest camera centre";
  table.header = {"ranked", "queries"};
  table.rows = {row("first", "nearest_in_top1"), row("in the top 3", "nearest_in_top3"),
                row("among the references used", "nearest_retrieved")};
  return table;
}

}  // namespace obscura
