#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "obscura/eval/accuracy.h"
#include "obscura/eval/report.h"
#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/pose_hypothesis.h"

namespace obscura {

// A query's matches with one reference judged by the true poses of both: the judge that
// tells a matching failure from a pose stage's. A pose near the truth has no more correct
// inliers than the matches hold, so where they hold too few, no solver, threshold or
// refinement can localize the query; only better matching (or another obfuscation) can.
struct TrueMatches {
  int agreeing = 0;      // within max_px (Sampson distance) of the true epipolar geometry
  // The agreeing expected by chance: the same matched keypoints of both images paired
  // with each other at random (cyclic shifts of the pairing), so it follows where the
  // keypoints lie and how long the epipolar lines run through the image.
  double by_chance = 0;
  double beyond_chance() const { return agreeing - by_chance; }
};

// Nothing when the two camera centres coincide (no epipolar geometry to judge by).
std::optional<TrueMatches> true_matches(const Camera& query_camera, const Rigid3d& query_truth,
                                        const Camera& reference_camera, const Rigid3d& reference_truth,
                                        const InlierMatches& matches, double max_px);

// The most true matches beyond chance that one reference holds, over the references in a
// query's details that were judged ("true_matches", "chance_matches"); nothing when none was.
std::optional<double> best_reference_beyond_chance(const nlohmann::json& query_details);

// Over the queries (outcomes and their details, in the same order) whose details were
// judged ("true_matches"): a query is a matching failure when no reference holds
// `min_inliers` matches that agree with the true poses beyond chance. A pose is drawn
// from a minimal sample in one reference and must gather that many inliers; matches
// spread thinly over many references, each near its chance rate, give RANSAC nothing to
// tell the true pose from the wrong ones by. {"max_epipolar_error_px", "min_inliers",
// "queries" (judged), "matching_failures" (names), "matchable_share" (the rest, of all
// judged: what a pose stage can be expected to localize at most), "matchable_localized"
// (per recall threshold key: the other queries localized within it, which is what the pose
// stage makes of what matching gave it), "matchable_rejected" (per key: the other queries
// not localized whose details hold a "rejected_pose_error" within it: right poses the track
// check threw away), "failures_localized" (the same as matchable_localized for the failures:
// localized all the same, which says how strict a bound this is)}. Null when no query
// was judged.
nlohmann::json matching_summary(const std::vector<QueryOutcome>& outcomes, const std::vector<nlohmann::json>& details,
                                const std::vector<RecallThreshold>& thresholds, int min_inliers, double max_px);

// The summary as a report table.
std::optional<ReportTable> matching_table(const nlohmann::json& summary);

}  // namespace obscura
