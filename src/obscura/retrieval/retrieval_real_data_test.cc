// Retrieval on Strecha scenes, leave-one-out, original images: global VLAD retrieval and
// its re-ranking by two-view verification.
#include <algorithm>
#include <cstdio>
#include <map>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "obscura/features/extractor.h"
#include "obscura/features/matcher.h"
#include "obscura/io/colmap_model.h"
#include "obscura/retrieval/reranking.h"
#include "obscura/retrieval/retrieval_index.h"
#include "obscura/retrieval/vlad.h"
#include "obscura/testing/testing.h"

namespace obscura {
namespace {

constexpr int kShortlist = 20;

// Each image in turn is the query; the map is the other images, with a vocabulary
// trained on them alone (RootSIFT at 640 px, 2000 keypoints, k = 64).
struct LeaveOneOut {
  std::vector<const ColmapImage*> images;
  std::vector<Camera> cameras;
  std::vector<Features> features;
  // Per query: the map images by global similarity (first kShortlist), and by the
  // distance of their centre from the query's.
  std::vector<std::vector<int>> retrieved, by_distance;
  std::vector<std::vector<float>> retrieval_scores;
  ColmapModel model;
};

LeaveOneOut run_global_retrieval(const std::string& scene) {
  LeaveOneOut run;
  const auto dir = testing::shared_data_dir() / "strecha" / scene;
  run.model = read_colmap_model(dir / "sparse");
  Params params;
  params.set("max_size", "640");
  params.set("max_keypoints", "2000");
  const auto extractor = make_extractor("rootsift", params, "");
  for (const auto& [id, image] : run.model.images) {
    run.images.push_back(&image);
    run.cameras.push_back(run.model.camera_of(image));
    run.features.push_back(extractor->extract(cv::imread((dir / "images" / image.name).string())));
  }
  VladOptions options;
  options.max_training_descriptors = 20000;
  const int n = static_cast<int>(run.images.size());
  for (int q = 0; q < n; ++q) {
    std::vector<const Features*> map_features;
    std::vector<int> map_images;
    for (int i = 0; i < n; ++i) {
      if (i == q) continue;
      map_features.push_back(&run.features[i]);
      map_images.push_back(i);
    }
    const VladVocabulary vocabulary = train_vlad(map_features, options);
    GlobalDescriptorSet set;
    set.method = vocabulary.method();
    set.descriptors.resize(n - 1, vocabulary.dimension());
    for (int j = 0; j < n - 1; ++j) {
      set.descriptors.row(j) = vlad_encode(vocabulary, *map_features[j]).transpose();
      set.names.push_back(run.images[map_images[j]]->name);
    }
    const RetrievalIndex index(set);
    std::vector<int> retrieved;
    std::vector<float> scores;
    for (const RetrievalHit& hit : index.search(vlad_encode(vocabulary, run.features[q]), std::min(kShortlist, n - 1),
                                                vocabulary.method())) {
      retrieved.push_back(map_images[hit.index]);
      scores.push_back(hit.score);
    }
    std::vector<std::pair<double, int>> distances;
    for (const int i : map_images) {
      distances.push_back({center_distance(run.images[i]->cam_from_world, run.images[q]->cam_from_world), i});
    }
    std::sort(distances.begin(), distances.end());
    std::vector<int> by_distance;
    for (const auto& [distance, i] : distances) by_distance.push_back(i);
    run.retrieved.push_back(std::move(retrieved));
    run.retrieval_scores.push_back(std::move(scores));
    run.by_distance.push_back(std::move(by_distance));
  }
  return run;
}

// The first `shortlist` retrieved images of every query with their matches.
std::vector<std::vector<RerankCandidate>> match_shortlists(const LeaveOneOut& run, int shortlist) {
  const MatcherOptions matcher = MatcherOptions::for_extractor("rootsift");
  std::vector<std::vector<RerankCandidate>> shortlists;
  for (size_t q = 0; q < run.images.size(); ++q) {
    const int size = std::min<int>(shortlist, static_cast<int>(run.retrieved[q].size()));
    std::vector<RerankCandidate> candidates;
    for (int r = 0; r < size; ++r) {
      const int reference = run.retrieved[q][r];
      RerankCandidate candidate;
      candidate.camera = run.cameras[reference];
      candidate.retrieval_score = run.retrieval_scores[q][r];
      for (const Match& match : match_features(run.features[q], run.features[reference], matcher)) {
        const Keypoint& a = run.features[q].keypoints[match.query];
        const Keypoint& b = run.features[reference].keypoints[match.reference];
        candidate.query_points.emplace_back(a.x, a.y);
        candidate.reference_points.emplace_back(b.x, b.y);
        candidate.scores.push_back(match.confidence);
      }
      candidates.push_back(std::move(candidate));
    }
    shortlists.push_back(std::move(candidates));
  }
  return shortlists;
}

// Every query's shortlist, re-ranked (as image indices).
std::vector<std::vector<int>> rerank(const LeaveOneOut& run, const std::vector<std::vector<RerankCandidate>>& shortlists,
                                     const RerankingOptions& options) {
  std::vector<std::vector<int>> reranked;
  for (size_t q = 0; q < shortlists.size(); ++q) {
    std::vector<int> order;
    for (const RerankedCandidate& c : rerank_by_verification(run.cameras[q], shortlists[q], options)) {
      order.push_back(run.retrieved[q][c.candidate]);
    }
    reranked.push_back(std::move(order));
  }
  return reranked;
}

// Queries whose nearest-centre camera is among the first `k` of their ranking.
int nearest_in_top(const LeaveOneOut& run, const std::vector<std::vector<int>>& ranking, int k) {
  int count = 0;
  for (size_t q = 0; q < ranking.size(); ++q) {
    const auto end = ranking[q].begin() + std::min<int>(k, static_cast<int>(ranking[q].size()));
    count += std::find(ranking[q].begin(), end, run.by_distance[q][0]) != end;
  }
  return count;
}

// The features were detected at 640 px; the threshold of 2 px at that resolution, in
// the full-resolution pixels the keypoints are given in.
RerankingOptions options_for(const LeaveOneOut& run) {
  RerankingOptions options;
  options.max_epipolar_error_px = 2.0 * std::max(run.cameras[0].width, run.cameras[0].height) / 640.0;
  return options;
}

// herzjesu-P25 was captured in two passes about a metre apart whose cameras differ by
// about 15° in orientation, so for a third of the queries the camera with the nearest
// centre belongs to the other pass and sees a visibly different view, while the images
// beside the query in its own pass (2–4 m away) overlap more. Appearance-based retrieval
// therefore ranks the nearest-centre camera in the top 3 for about 70 % of queries, and
// in the top 10 for all of them; the top 3 holds one of the three nearest cameras.
// Re-ranking the top 10 by the parallax of verified matches (which grows with the
// distance between the centres) puts the nearest-centre camera in the top 3 for all 25;
// by the verified inlier count, which rewards the overlapping same-pass neighbours, for
// about 80 %.
TEST(HerzJesuLeaveOneOut, ReRankingByParallaxPutsTheNearestCameraInTheTop3) {
  OBSCURA_REQUIRE_DATA();
  const LeaveOneOut run = run_global_retrieval("herzjesu-P25");
  const int n = static_cast<int>(run.images.size());
  int near_in_top3 = 0;
  for (int q = 0; q < n; ++q) {
    bool near = false;
    for (int r = 0; r < 3; ++r) {
      for (int t = 0; t < 3; ++t) near |= run.retrieved[q][r] == run.by_distance[q][t];
    }
    near_in_top3 += near;
  }
  const auto shortlists = match_shortlists(run, 10);
  RerankingOptions options = options_for(run);
  const auto by_parallax = rerank(run, shortlists, options);
  options.score = RerankScore::kInliers;
  const auto by_inliers = rerank(run, shortlists, options);
  std::printf("herzjesu-P25 leave-one-out, %d queries, nearest camera in top 3 / top 1: global %d / %d (in top 10: "
              "%d; one of the 3 nearest in top 3: %d), top 10 re-ranked by parallax %d / %d, by inliers %d / %d\n",
              n, nearest_in_top(run, run.retrieved, 3), nearest_in_top(run, run.retrieved, 1),
              nearest_in_top(run, run.retrieved, 10), near_in_top3, nearest_in_top(run, by_parallax, 3),
              nearest_in_top(run, by_parallax, 1), nearest_in_top(run, by_inliers, 3), nearest_in_top(run, by_inliers, 1));
  EXPECT_GE(nearest_in_top(run, run.retrieved, 10), 0.9 * n);
  EXPECT_GE(near_in_top3, 0.9 * n);
  EXPECT_GE(nearest_in_top(run, run.retrieved, 3), 0.6 * n);
  EXPECT_GE(nearest_in_top(run, by_parallax, 3), 0.9 * n);
  EXPECT_GT(nearest_in_top(run, by_parallax, 3), nearest_in_top(run, run.retrieved, 3));
  EXPECT_GT(nearest_in_top(run, by_parallax, 1), nearest_in_top(run, run.retrieved, 1));
}

// fountain-P11 (one pass, 11 images): global retrieval already has the nearest camera
// in its top 3 for every query; re-ranking must keep that and not lose any top 1.
TEST(FountainLeaveOneOut, ReRankingByParallaxKeepsTheNearestCameraInTheTop3) {
  OBSCURA_REQUIRE_DATA();
  const LeaveOneOut run = run_global_retrieval("fountain-P11");
  const int n = static_cast<int>(run.images.size());
  const auto by_parallax = rerank(run, match_shortlists(run, 10), options_for(run));
  std::printf("fountain-P11 leave-one-out, %d queries, nearest camera in top 3 / top 1: global %d / %d, re-ranked "
              "by parallax %d / %d\n",
              n, nearest_in_top(run, run.retrieved, 3), nearest_in_top(run, run.retrieved, 1),
              nearest_in_top(run, by_parallax, 3), nearest_in_top(run, by_parallax, 1));
  EXPECT_GE(nearest_in_top(run, by_parallax, 3), nearest_in_top(run, run.retrieved, 3));
  EXPECT_GE(nearest_in_top(run, by_parallax, 1), nearest_in_top(run, run.retrieved, 1));
  EXPECT_GE(nearest_in_top(run, by_parallax, 3), 0.9 * n);
}

}  // namespace
}  // namespace obscura
