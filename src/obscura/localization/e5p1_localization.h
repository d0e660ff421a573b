#pragma once

#include <vector>

#include "obscura/features/features.h"
#include "obscura/localization/candidates.h"
#include "obscura/localization/localize_options.h"
#include "obscura/localization/pose_hypothesis.h"
#include "obscura/map/loaded_map.h"

namespace obscura {

// The semi-generalized relative pose (E5+1) by LO-RANSAC on the candidates' matches.
// With options.track_check on, the pose is then checked, and with refine_pose
// re-estimated, on query points triangulated from its inlier matches (and, with
// options.guided.tracks, from matches found again along its epipolar lines); the
// hypothesis more triangulated points agree with wins.
PoseHypothesis localize_e5p1(const LoadedMap& map, const Camera& query_camera, const Features& query,
                             const std::vector<Candidate>& candidates, const LocalizeOptions& options);

}  // namespace obscura
