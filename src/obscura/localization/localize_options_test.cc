#include "obscura/localization/localize_options.h"

#include <functional>

#include <gtest/gtest.h>

#include "obscura/util/error.h"

namespace obscura {
namespace {

// The message check() throws for options spoiled by `spoil`; empty when it accepts them.
std::string check_message(const std::function<void(LocalizeOptions&)>& spoil) {
  LocalizeOptions options;
  spoil(options);
  try {
    options.check();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(LocalizeOptionsTest, DefaultsAreValid) { EXPECT_EQ(check_message([](LocalizeOptions&) {}), ""); }

TEST(LocalizeOptionsTest, CheckNamesTheFieldPathExpectedAndActual) {
  EXPECT_EQ(check_message([](LocalizeOptions& o) { o.rerank.shortlist = -1; }),
            "rerank.shortlist: expected >= 0, got -1");
  EXPECT_EQ(check_message([](LocalizeOptions& o) { o.rerank.shortlist = 3; }),
            "rerank.shortlist: expected 0 (top_k) or at least top_k (10), got 3");
  EXPECT_EQ(check_message([](LocalizeOptions& o) { o.top_k = 0; }), "top_k: expected >= 1, got 0");
  EXPECT_EQ(check_message([](LocalizeOptions& o) { o.matching.min_matches_per_reference = 0; }),
            "matching.min_matches_per_reference: expected >= 1, got 0");
  EXPECT_EQ(check_message([](LocalizeOptions& o) { o.track_check.min_agreement = 1.5; }),
            "track_check.min_agreement: expected a fraction in [0, 1], got 1.5");
  EXPECT_EQ(check_message([](LocalizeOptions& o) { o.track_check.min_epipolar_plane_angle_deg = 90; }),
            "track_check.min_epipolar_plane_angle_deg: expected degrees in [0, 90), got 90");
  EXPECT_EQ(check_message([](LocalizeOptions& o) { o.track_check.min_epipolar_plane_angle_deg = -1; }),
            "track_check.min_epipolar_plane_angle_deg: expected degrees in [0, 90), got -1");
  EXPECT_EQ(check_message([](LocalizeOptions& o) { o.guided.matching.ratio = 0; }),
            "guided.matching.ratio: expected in (0, 1], got 0");
  EXPECT_EQ(check_message([](LocalizeOptions& o) { o.ransac.max_iterations = 0; }),
            "ransac.max_iterations: expected >= 1, got 0");
  EXPECT_EQ(check_message([](LocalizeOptions& o) { o.ransac.confidence = 1; }).rfind("ransac confidence", 0), 0u);
  EXPECT_EQ(check_message([](LocalizeOptions& o) { o.triangulation.gates.max_error_px = 0; }),
            "triangulation.gates.max_error_px: expected > 0, got 0");
  EXPECT_EQ(check_message([](LocalizeOptions& o) { o.refinement.max_error_px = -1; }),
            "refinement.max_error_px: expected > 0, got -1");
  EXPECT_NE(check_message([](LocalizeOptions& o) { o.refinement.segment_matching.min_pair_iou = 2; }), "");
}

TEST(LocalizeOptionsTest, StageRansacTakesTheStageThresholdAndCapsMinIterations) {
  RansacOptions ransac;
  ransac.seed = 9;
  ransac.min_iterations = 500;
  ransac.max_iterations = 50;
  const RansacOptions stage = stage_ransac(ransac, 2.5);
  EXPECT_EQ(stage.max_error, 2.5);
  EXPECT_EQ(stage.seed, 9u);
  EXPECT_EQ(stage.min_iterations, 50);
  EXPECT_EQ(stage.max_iterations, 50);
  // So a small max_iterations alone is valid.
  EXPECT_EQ(check_message([](LocalizeOptions& o) { o.ransac.max_iterations = 50; }), "");
}

TEST(LocalizeOptionsTest, ReferencesRetrievedIsTheShortlistOnlyWhenReRanking) {
  LocalizeOptions options;
  options.rerank.shortlist = 25;
  EXPECT_EQ(references_retrieved(options), 25);
  options.rerank.score.reset();
  EXPECT_EQ(references_retrieved(options), 10);
}

TEST(LocalizeOptionsTest, EnumParsersNameTheFieldTheCallerGives) {
  EXPECT_EQ(parse_pose_solver("lt"), PoseSolver::kLocalTriangulation);
  EXPECT_EQ(pose_solver_name(parse_pose_solver("e5p1")), "e5p1");
  EXPECT_EQ(pose_solver_name(parse_pose_solver("e5p1+lt")), "e5p1+lt");
  try {
    parse_pose_solver("p3p", "query.options.solver");
    ADD_FAILURE() << "p3p accepted";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "query.options.solver: expected e5p1, lt or e5p1+lt, got 'p3p'");
  }
  EXPECT_EQ(parse_pose_refinement("segments+features"), PoseRefinement::kSegmentsAndFeatures);
  EXPECT_EQ(pose_refinement_name(PoseRefinement::kSegments), "segments");
  try {
    parse_pose_refinement("centroids");
    ADD_FAILURE() << "centroids accepted";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "refinement.method: expected none, segments or segments+features, got 'centroids'");
  }
}

}  // namespace
}  // namespace obscura
