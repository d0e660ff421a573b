#pragma once

#include <vector>

#include "obscura/features/features.h"
#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/localization/guided_matching.h"
#include "obscura/localization/query_tracks.h"

namespace obscura {

// A reference image with its known pose and its features.
struct GuidedReference {
  const Camera* camera = nullptr;
  Rigid3d cam_from_world;
  const Features* features = nullptr;
};

// Matches the query again in every reference, along the epipolar lines that
// `query_from_world` predicts (match_along_epipolar_lines), and returns the matches as
// observations for local triangulation (observation.reference = position in
// `references`, query_keypoint set, so matches of one query keypoint form one track).
// At most `max_matches_per_reference` per reference, the most confident (0: all). The
// references are matched on `threads` threads; the result does not depend on it.
//
// Why it fixes E5+1's scale although the matches are chosen by the E5+1 pose: when the
// reference centres lie near a line through the query, sliding the query along that line
// leaves the epipolar lines almost where they were, so the true matches still fall in the
// band; their points are then triangulated from the references' poses alone, and a pose
// estimated from those points no longer depends on the scale E5+1 chose.
std::vector<QueryObservation> match_tracks_along_epipolar_lines(const Features& query, const Camera& query_camera,
                                                                const Rigid3d& query_from_world,
                                                                const std::vector<GuidedReference>& references,
                                                                const GuidedMatchingOptions& options,
                                                                int max_matches_per_reference, int threads = 1);

}  // namespace obscura
