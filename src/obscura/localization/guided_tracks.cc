#include "obscura/localization/guided_tracks.h"

#include "obscura/util/error.h"
#include "obscura/util/parallel.h"

namespace obscura {

std::vector<QueryObservation> match_tracks_along_epipolar_lines(const Features& query, const Camera& query_camera,
                                                                const Rigid3d& query_from_world,
                                                                const std::vector<GuidedReference>& references,
                                                                const GuidedMatchingOptions& options,
                                                                int max_matches_per_reference, int threads) {
  for (size_t r = 0; r < references.size(); ++r) {
    if (references[r].camera == nullptr || references[r].features == nullptr) {
      fail("guided tracks: reference {} has no camera or no features", r);
    }
  }
  std::vector<std::vector<Match>> matches(references.size());
  parallel_for(references.size(), threads, [&](size_t r) {
    const GuidedReference& reference = references[r];
    matches[r] = match_along_epipolar_lines(query, query_camera, query_from_world, *reference.features,
                                            *reference.camera, reference.cam_from_world, options);
    keep_most_confident(matches[r], max_matches_per_reference);
  });
  std::vector<QueryObservation> observations;
  for (size_t r = 0; r < references.size(); ++r) {
    for (const Match& match : matches[r]) {
      const Keypoint& q = query.keypoints[match.query];
      const Keypoint& k = references[r].features->keypoints[match.reference];
      observations.push_back({static_cast<int>(r), q.position(), k.position(), match.query, match.confidence});
    }
  }
  return observations;
}

}  // namespace obscura
