#include "obscura/eval/map_matchability.h"

#include <algorithm>
#include <mutex>
#include <optional>
#include <utility>

#include "obscura/eval/true_matches.h"
#include "obscura/features/matcher.h"
#include "obscura/util/error.h"
#include "obscura/util/parallel.h"

namespace obscura {
namespace {

// Each reference's nearest other references by centre, nearest first; ties by map order.
std::vector<std::vector<size_t>> nearest_references(const LoadedMap& map, int neighbours) {
  const size_t n = map.references.size();
  std::vector<std::vector<size_t>> nearest(n);
  for (size_t a = 0; a < n; ++a) {
    std::vector<std::pair<double, size_t>> by_distance;
    for (size_t b = 0; b < n; ++b) {
      const double distance = center_distance(map.references[a].cam_from_world, map.references[b].cam_from_world);
      if (b != a && distance > 1e-9) by_distance.emplace_back(distance, b);
    }
    std::sort(by_distance.begin(), by_distance.end());
    for (size_t k = 0; k < by_distance.size() && k < static_cast<size_t>(neighbours); ++k) {
      nearest[a].push_back(by_distance[k].second);
    }
  }
  return nearest;
}

NeighbourMatches judge_pair(const LoadedReference& a, const LoadedReference& b, const MatcherOptions& matcher,
                            double max_px) {
  const InlierMatches pixels = matched_pixels(a.features, b.features, match_features(a.features, b.features, matcher));
  NeighbourMatches judged;
  judged.matches = static_cast<int>(pixels.size());
  if (const std::optional<TrueMatches> counted =
          true_matches(a.camera, a.cam_from_world, b.camera, b.cam_from_world, pixels, max_px)) {
    judged.agreeing = counted->agreeing;
    judged.by_chance = counted->by_chance;
  }
  return judged;
}

}  // namespace

int MapMatchability::matchable() const {
  return static_cast<int>(std::count_if(references.begin(), references.end(),
                                        [](const ReferenceMatchability& r) { return r.matchable; }));
}

double MapMatchability::matchable_share() const {
  return references.empty() ? 0.0 : static_cast<double>(matchable()) / static_cast<double>(references.size());
}

void MapMatchabilityOptions::check() const {
  if (neighbours < 1) fail("map matchability: neighbours must be >= 1 (got {})", neighbours);
  if (threads < 1) fail("map matchability: threads must be >= 1 (got {})", threads);
}

MapMatchability map_matchability(const LoadedMap& map, const LocalizeOptions& localize,
                                 const MapMatchabilityOptions& options, const MatchabilityProgress& progress) {
  options.check();
  localize.check();
  MatcherOptions matcher = map.matcher;
  matcher.top_n = localize.matching.matches_per_pair;
  const std::vector<std::vector<size_t>> nearest = nearest_references(map, options.neighbours);

  // Each unordered pair is matched once, the lower index as the "query".
  std::vector<std::pair<size_t, size_t>> pairs;
  for (size_t a = 0; a < nearest.size(); ++a) {
    for (size_t b : nearest[a]) pairs.emplace_back(std::min(a, b), std::max(a, b));
  }
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  std::vector<NeighbourMatches> judged(pairs.size());
  std::mutex reporting;
  size_t done = 0;
  parallel_for(pairs.size(), options.threads, [&](size_t p) {
    const auto [a, b] = pairs[p];
    judged[p] = judge_pair(map.references[a], map.references[b], matcher, localize.max_epipolar_error_px);
    const std::lock_guard lock(reporting);
    ++done;
    if (progress) progress(done, pairs.size());
  });

  MapMatchability result;
  result.min_inliers = localize.min_inliers;
  result.max_epipolar_error_px = localize.max_epipolar_error_px;
  for (size_t a = 0; a < nearest.size(); ++a) {
    ReferenceMatchability reference;
    reference.name = map.references[a].name;
    for (size_t b : nearest[a]) {
      const size_t p = std::lower_bound(pairs.begin(), pairs.end(), std::make_pair(std::min(a, b), std::max(a, b))) -
                       pairs.begin();
      reference.neighbours.push_back(judged[p]);
      reference.neighbours.back().name = map.references[b].name;
    }
    if (!reference.neighbours.empty()) {
      reference.best_beyond_chance =
          std::max_element(reference.neighbours.begin(), reference.neighbours.end(),
                           [](const NeighbourMatches& x, const NeighbourMatches& y) {
                             return x.beyond_chance() < y.beyond_chance();
                           })->beyond_chance();
      reference.matchable = reference.best_beyond_chance >= localize.min_inliers;
    }
    result.references.push_back(std::move(reference));
  }
  return result;
}

nlohmann::json map_matchability_json(const MapMatchability& matchability) {
  nlohmann::json unmatchable = nlohmann::json::array();
  nlohmann::json per_reference = nlohmann::json::array();
  for (const ReferenceMatchability& reference : matchability.references) {
    if (!reference.matchable) unmatchable.push_back(reference.name);
    nlohmann::json neighbours = nlohmann::json::array();
    for (const NeighbourMatches& neighbour : reference.neighbours) {
      neighbours.push_back({{"name", neighbour.name},
                            {"matches", neighbour.matches},
                            {"agreeing", neighbour.agreeing},
                            {"by_chance", neighbour.by_chance}});
    }
    per_reference.push_back({{"name", reference.name},
                             {"best_beyond_chance", reference.best_beyond_chance},
                             {"matchable", reference.matchable},
                             {"neighbours", neighbours}});
  }
  return {{"min_inliers", matchability.min_inliers},
          {"max_epipolar_error_px", matchability.max_epipolar_error_px},
          {"references", matchability.references.size()},
          {"matchable", matchability.matchable()},
          {"matchable_share", matchability.matchable_share()},
          {"unmatchable", unmatchable},
          {"per_reference", per_reference}};
}

}  // namespace obscura
