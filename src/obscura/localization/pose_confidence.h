#pragma once

#include "obscura/localization/localize_options.h"
#include "obscura/localization/pose_hypothesis.h"

namespace obscura {

// A score in [0, 1] for how far a localized pose can be trusted, from what supports it
// geometrically; 0 for a query not localized. It is the product of three terms, each in
// [0, 1] and each falling where poses were seen to fail:
//   agreement: the share of the track check's points (query points triangulated from the
//     references alone) that the pose reprojects — a pose whose scale or position is off
//     reprojects few of them. 0 when no points were checked (track check off).
//   support:   1 − exp(−n / (2 · track_check.min_tracks)), n the agreeing points that place
//     the pose (with the position test, track_check.h; else all agreeing points): a
//     handful of them is a share of little meaning (0.63 at twice the check's minimum),
//     and points that would look the same from one step of the map away say nothing of
//     where along it the query is.
//   spread:    min(1, n_eff − 1), n_eff = (Σ nᵢ)² / Σ nᵢ² the effective number of
//     references over the inliers nᵢ per reference: a pose whose inliers lie in one
//     reference has neither E5+1's scale nor a triangulation baseline (end-of-path
//     queries), 1 from two evenly used references on.
// Its calibration (recall of the queries kept above a score) is measured by eval.
double pose_confidence(const PoseHypothesis& pose, const TrackCheckOptions& check);

}  // namespace obscura
