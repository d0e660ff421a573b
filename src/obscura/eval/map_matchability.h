#pragma once

#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "obscura/localization/localize_options.h"
#include "obscura/map/loaded_map.h"

namespace obscura {

// How well a map's obfuscated references match each other, judged by their own known
// poses: a forecast of where queries will fail, before any query is taken. A query taken
// near a reference sees about what that reference sees; when not even the reference's
// nearest neighbours hold `min_inliers` matches that agree with the known poses beyond
// chance, a query there is a matching failure for any pose stage (eval/true_matches.h).
// On Lund's borders the references of the street with the hedges are the ones eval finds
// unmatchable as queries (docs/accuracy.md).
struct NeighbourMatches {
  std::string name;
  int matches = 0;
  int agreeing = 0;  // within max_epipolar_error_px (Sampson) of the known poses' geometry
  double by_chance = 0;
  double beyond_chance() const { return agreeing - by_chance; }
};

struct ReferenceMatchability {
  std::string name;
  std::vector<NeighbourMatches> neighbours;  // nearest centres first
  double best_beyond_chance = 0;             // over the neighbours
  bool matchable = false;                    // best_beyond_chance >= min_inliers
};

struct MapMatchability {
  int min_inliers = 0;
  double max_epipolar_error_px = 0;
  std::vector<ReferenceMatchability> references;  // in the map's order
  int matchable() const;
  double matchable_share() const;
};

struct MapMatchabilityOptions {
  int neighbours = 3;  // nearest reference centres each reference is matched with
  int threads = 1;
  void check() const;
};

// Called after each matched pair of references, one call at a time.
using MatchabilityProgress = std::function<void(size_t done, size_t total)>;

// Matches every reference with its nearest references as the localizer matches a query
// (the map's matcher, `localize.matching.matches_per_pair`) and judges the matches with
// `localize.max_epipolar_error_px` and `localize.min_inliers`. References at the same
// centre are skipped (no epipolar geometry to judge by). Deterministic; the result does
// not depend on `threads`.
MapMatchability map_matchability(const LoadedMap& map, const LocalizeOptions& localize,
                                 const MapMatchabilityOptions& options, const MatchabilityProgress& progress = {});

// {"min_inliers", "max_epipolar_error_px", "references", "matchable", "matchable_share",
//  "unmatchable" (names), "per_reference": [{"name", "best_beyond_chance", "matchable",
//  "neighbours": [{"name", "matches", "agreeing", "by_chance"}]}]}
nlohmann::json map_matchability_json(const MapMatchability& matchability);

}  // namespace obscura
