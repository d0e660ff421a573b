#pragma once

#include <vector>

#include "obscura/features/features.h"
#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"

namespace obscura {

struct GuidedMatchingOptions {
  // A reference keypoint is a candidate for a query keypoint when it lies within this
  // distance (reference pixels) of the query keypoint's epipolar line.
  double max_epipolar_distance_px = 4.0;
  // Lowe's ratio test among the candidates on the line only: the geometry has already
  // removed most look-alikes, so a looser ratio than unguided matching keeps more
  // correct matches on repetitive obfuscated images.
  double ratio = 0.9;
  void check() const;
};

// Matches `query` to `reference` given a first estimate of the query pose and the
// reference's known pose: each query keypoint is compared only with the reference
// keypoints near its epipolar line whose triangulated point lies in front of both
// cameras; the nearest descriptor is kept when it passes the ratio test among those
// candidates (a lone candidate passes) and is the query keypoint's mutual nearest on the
// line. Confidence is 1 − d1/d2 (1 for a lone candidate), as in match_features. Matches
// come back most confident first. Both feature sets must share a descriptor type.
std::vector<Match> match_along_epipolar_lines(const Features& query, const Camera& query_camera,
                                              const Rigid3d& query_from_world, const Features& reference,
                                              const Camera& reference_camera, const Rigid3d& reference_from_world,
                                              const GuidedMatchingOptions& options);

}  // namespace obscura
