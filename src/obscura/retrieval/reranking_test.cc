#include "obscura/retrieval/reranking.h"

#include <gtest/gtest.h>

#include "obscura/geometry/pose_matrix.h"
#include "obscura/geometry/synthetic.h"
#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

const Camera kCamera{CameraModel::kPinhole, 1000, 800, {800, 800, 500, 400}};

// A facade 10 m in front of the query (points spread over 12 x 8 m and 1 m of depth),
// seen by references whose centres lie `offset` metres to the side of the query's.
struct Facade {
  PoseMatrix query = look_at({0, 0, 0}, {0, 10, 0});
  std::vector<Eigen::Vector3d> points;

  explicit Facade(Random& random) {
    for (int i = 0; i < 3000; ++i) {
      points.emplace_back(random.uniform(-6, 6), random.uniform(9.5, 10.5), random.uniform(-4, 4));
    }
  }

  // Up to `count` matches with 0.5 px noise; the reference looks at `target`.
  RerankCandidate candidate(Random& random, double offset, const Eigen::Vector3d& target, int count,
                            float retrieval_score) const {
    const PoseMatrix reference = look_at({offset, 0, 0}, target);
    RerankCandidate candidate;
    candidate.camera = kCamera;
    candidate.retrieval_score = retrieval_score;
    for (const Eigen::Vector3d& X : points) {
      if (static_cast<int>(candidate.query_points.size()) == count) break;
      const Eigen::Vector3d a = query * X, b = reference * X;
      if (a.z() <= 0 || b.z() <= 0) continue;
      const Eigen::Vector2d p = kCamera.project(a) + 0.5 * Eigen::Vector2d(random.normal(), random.normal());
      const Eigen::Vector2d q = kCamera.project(b) + 0.5 * Eigen::Vector2d(random.normal(), random.normal());
      if (p.x() < 0 || p.y() < 0 || p.x() >= 1000 || p.y() >= 800 || q.x() < 0 || q.y() < 0 || q.x() >= 1000 ||
          q.y() >= 800) {
        continue;
      }
      candidate.query_points.push_back(p);
      candidate.reference_points.push_back(q);
    }
    return candidate;
  }
};

RerankCandidate random_matches(Random& random, int count, float retrieval_score) {
  RerankCandidate candidate;
  candidate.camera = kCamera;
  candidate.retrieval_score = retrieval_score;
  for (int i = 0; i < count; ++i) {
    candidate.query_points.emplace_back(random.uniform(0, 1000), random.uniform(0, 800));
    candidate.reference_points.emplace_back(random.uniform(0, 1000), random.uniform(0, 800));
  }
  return candidate;
}

std::vector<int> order_of(const std::vector<RerankedCandidate>& reranked) {
  std::vector<int> order;
  for (const RerankedCandidate& c : reranked) order.push_back(c.candidate);
  return order;
}

// The retrieval order puts an unrelated image first and the nearest reference (1 m
// away, turned by about 15° as in a second capture pass, sharing fewer matches) last of
// the true ones.
std::vector<RerankCandidate> shortlist(Random& random, const Facade& facade) {
  std::vector<RerankCandidate> candidates;
  candidates.push_back(random_matches(random, 300, 0.9f));                       // 0: unrelated
  candidates.push_back(facade.candidate(random, 4.0, {4, 10, 0}, 400, 0.8f));   // 1: 4 m
  candidates.push_back(facade.candidate(random, 2.0, {2, 10, 0}, 300, 0.7f));   // 2: 2 m
  candidates.push_back(facade.candidate(random, 1.0, {-1.6, 10, 0}, 150, 0.6f));  // 3: 1 m, turned
  candidates.push_back(facade.candidate(random, 0.5, {0.5, 10, 0}, 4, 0.5f));   // 4: too few matches
  return candidates;
}

TEST(Reranking, ParallaxOrdersVerifiedReferencesByTheDistanceOfTheirCentres) {
  Random random(1);
  const Facade facade(random);
  const std::vector<RerankCandidate> candidates = shortlist(random, facade);
  const std::vector<RerankedCandidate> reranked = rerank_by_verification(kCamera, candidates, {});
  EXPECT_EQ(order_of(reranked), (std::vector<int>{3, 2, 1, 0, 4}));
  // Parallax over a 10 m deep facade: about baseline / depth.
  ASSERT_TRUE(reranked[0].verified && reranked[1].verified && reranked[2].verified);
  EXPECT_NEAR(reranked[0].median_parallax_deg, 5.7, 1.5);
  EXPECT_NEAR(reranked[1].median_parallax_deg, 11.3, 2.0);
  EXPECT_NEAR(reranked[2].median_parallax_deg, 22, 4.0);
  EXPECT_GE(reranked[0].num_inliers, 140);
  EXPECT_FALSE(reranked[3].verified);
  EXPECT_FALSE(reranked[4].verified);
}

TEST(Reranking, InliersOrderVerifiedReferencesBySharedMatches) {
  Random random(2);
  const Facade facade(random);
  RerankingOptions options;
  options.score = RerankScore::kInliers;
  const std::vector<RerankedCandidate> reranked =
      rerank_by_verification(kCamera, shortlist(random, facade), options);
  EXPECT_EQ(order_of(reranked), (std::vector<int>{1, 2, 3, 0, 4}));
}

TEST(Reranking, DeterministicForASeedAndUnverifiedKeepTheRetrievalOrder) {
  Random random(3);
  std::vector<RerankCandidate> candidates;
  for (int i = 0; i < 4; ++i) candidates.push_back(random_matches(random, 50, 0.1f * static_cast<float>(i)));
  const std::vector<RerankedCandidate> first = rerank_by_verification(kCamera, candidates, {});
  EXPECT_EQ(order_of(first), (std::vector<int>{3, 2, 1, 0}));
  const std::vector<RerankedCandidate> second = rerank_by_verification(kCamera, candidates, {});
  for (size_t i = 0; i < first.size(); ++i) EXPECT_EQ(first[i].num_inliers, second[i].num_inliers);
}

TEST(Reranking, OptionsAndNamesAreChecked) {
  RerankingOptions options;
  options.min_inliers = 4;
  EXPECT_THROW(options.check(), Error);
  options = {};
  options.max_epipolar_error_px = 0;
  EXPECT_THROW(options.check(), Error);
  options = {};
  options.ransac_max_iterations = 0;
  EXPECT_THROW(options.check(), Error);
  EXPECT_EQ(parse_rerank_score("inliers"), RerankScore::kInliers);
  EXPECT_EQ(rerank_score_name(parse_rerank_score("parallax")), "parallax");
  EXPECT_THROW(parse_rerank_score("area"), Error);
}

}  // namespace
}  // namespace obscura
