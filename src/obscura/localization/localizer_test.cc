#include "obscura/localization/localizer.h"

#include <algorithm>

#include <gtest/gtest.h>

#include "obscura/io/colmap_model.h"
#include "obscura/io/image_codec.h"
#include "obscura/localization/localization_json.h"
#include "obscura/map/map_builder.h"
#include "obscura/testing/scenes.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

// Maps of fountain-P11 images 0002-0006, one per method, shared by the tests (built once
// for all of this executable's processes).
class LocalizerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (testing::shared_data_dir().empty() || testing::shared_models_dir().empty()) return;
    dir_ = testing::shared_fixture_dir("localizer-fountain-maps", [](const fs::path& dir) {
      testing::write_model_subset(testing::fountain_dir() / "sparse",
                                  {"0002.jpg", "0003.jpg", "0004.jpg", "0005.jpg", "0006.jpg"}, dir / "model");
      for (const char* method : {"original", "canny", "segment"}) {
        MapBuildOptions options;
        options.images_dir = testing::fountain_dir() / "images";
        options.model_dir = dir / "model";
        options.obfuscation.method = method;
        options.features.params = Params::parse({"max_size=1024", "max_keypoints=4000"});
        options.retrieval.params = Params::parse({"clusters=16"});
        options.models_dir = testing::shared_models_dir();
        build_map(options, dir / (std::string(method) + ".obscura"));
      }
    });
  }

  void SetUp() override {
    OBSCURA_REQUIRE_DATA();
    OBSCURA_REQUIRE_MODELS();
  }

  QueryInput query(const std::string& name) const {
    const ColmapModel model = read_colmap_model(dir_ / "model");
    const ColmapImage& image = *model.find_image(name);
    QueryInput query;
    query.name = name;
    query.image = read_image(testing::fountain_dir() / "images" / name);
    query.camera = model.camera_of(image);
    query.exclude_reference = name;
    truth_ = image.cam_from_world;
    return query;
  }

  // LT alone, with or without its track completion.
  static LocalizeOptions lt_options(bool complete_tracks) {
    LocalizeOptions options;
    options.solver = PoseSolver::kLocalTriangulation;
    options.guided.lt_tracks = complete_tracks;
    return options;
  }

  Localizer localizer(const std::string& method) const {
    return Localizer(dir_ / (method + ".obscura"), {testing::shared_models_dir(), std::nullopt});
  }

  static fs::path dir_;
  mutable Rigid3d truth_;
};
fs::path LocalizerTest::dir_;

TEST_F(LocalizerTest, BothSolversLocalizeALeftOutReference) {
  const Localizer original = localizer("original");
  for (const PoseSolver solver : {PoseSolver::kE5p1, PoseSolver::kLocalTriangulation}) {
    LocalizeOptions options;
    options.solver = solver;
    const LocalizationResult result = original.localize(query("0004.jpg"), options);
    ASSERT_TRUE(result.localized) << result.reason;
    EXPECT_LT(center_distance(result.cam_from_world, truth_), 0.05) << pose_solver_name(solver);
    EXPECT_LT(rotation_distance_deg(result.cam_from_world, truth_), 0.5) << pose_solver_name(solver);
    ASSERT_EQ(result.references.size(), 4u);  // the query itself is left out
    for (const ReferenceOutcome& reference : result.references) {
      EXPECT_NE(reference.name, "0004.jpg");
      // Every match is reported as pixels, the inliers among them (for judging by the truth).
      ASSERT_EQ(reference.matched_points.size(), static_cast<size_t>(reference.matches)) << reference.name;
      for (const auto& inlier : reference.inlier_matches) {
        EXPECT_NE(std::find(reference.matched_points.begin(), reference.matched_points.end(), inlier),
                  reference.matched_points.end())
            << reference.name;
      }
    }
    EXPECT_GE(result.num_inliers, 100);
    EXPECT_GT(result.timings.total_ms, 0);
    // The pose's covariance from the points it was estimated from.
    ASSERT_TRUE(result.uncertainty) << pose_solver_name(solver);
    EXPECT_GE(result.uncertainty->num_points, 10);
    EXPECT_GT(result.uncertainty->pixel_sigma, 0.05);
    EXPECT_LT(result.uncertainty->pixel_sigma, 2.0);
    EXPECT_GT(result.uncertainty->position_sigma(), 0);
    EXPECT_LT(result.uncertainty->position_sigma(), 0.05);
    const nlohmann::json json = localization_result_to_json(result)["uncertainty"];
    EXPECT_DOUBLE_EQ(json["position_sigma"].get<double>(), result.uncertainty->position_sigma());
    ASSERT_EQ(json["covariance"].size(), 6u);
    EXPECT_EQ(json["covariance"][5].size(), 6u);
  }
}

// The final pose is refined on its points and every other match; without the refinement
// it is the points' own pose, and the uncertainty is of the points either way.
TEST_F(LocalizerTest, TheJointRefinementUsesTheMatchesNoPointHolds) {
  const Localizer segment = localizer("segment");
  const LocalizationResult joint = segment.localize(query("0004.jpg"), {});
  LocalizeOptions points_only;
  points_only.joint_refinement = false;
  const LocalizationResult alone = segment.localize(query("0004.jpg"), points_only);
  ASSERT_TRUE(joint.localized && alone.localized) << joint.reason << alone.reason;
  ASSERT_TRUE(joint.joint_refinement);
  EXPECT_FALSE(alone.joint_refinement);
  EXPECT_GE(joint.joint_refinement->points, 10);
  EXPECT_GT(joint.joint_refinement->matches, joint.joint_refinement->points);
  const nlohmann::json json = localization_result_to_json(joint)["joint_refinement"];
  EXPECT_EQ(json["matches"], joint.joint_refinement->matches);
  // It moves the pose, by less than the pose's own uncertainty allows for, and stays near
  // the truth.
  const double moved = center_distance(joint.cam_from_world, alone.cam_from_world);
  EXPECT_GT(moved, 0);
  ASSERT_TRUE(alone.uncertainty);
  EXPECT_LT(moved, 5 * alone.uncertainty->position_sigma());
  EXPECT_LT(center_distance(joint.cam_from_world, truth_), 0.05);
  EXPECT_EQ(joint.num_inliers, alone.num_inliers);
}

// Keypoints on segment borders are less precise than on the photo: the residuals say so,
// and the pose's covariance grows with them.
TEST_F(LocalizerTest, TheUncertaintyFollowsThePrecisionOfTheKeypoints) {
  const LocalizationResult original = localizer("original").localize(query("0004.jpg"), {});
  const LocalizationResult segment = localizer("segment").localize(query("0004.jpg"), {});
  ASSERT_TRUE(original.localized && segment.localized) << original.reason << segment.reason;
  ASSERT_TRUE(original.uncertainty && segment.uncertainty);
  EXPECT_GT(segment.uncertainty->pixel_sigma, 1.5 * original.uncertainty->pixel_sigma);
  EXPECT_GT(segment.uncertainty->position_sigma(), original.uncertainty->position_sigma());
}

// fountain-P11 was shot along one path, so the two references nearest 0004 are
// 0003 and 0005; re-ranking all four by parallax must keep those two for top_k = 2.
TEST_F(LocalizerTest, ReRankingKeepsTheNearestVerifiedReferences) {
  const Localizer original = localizer("original");
  const ColmapModel model = read_colmap_model(dir_ / "model");
  LocalizeOptions options;
  options.top_k = 2;
  options.rerank.shortlist = 4;
  const LocalizationResult result = original.localize(query("0004.jpg"), options);
  ASSERT_TRUE(result.localized) << result.reason;
  ASSERT_EQ(result.retrieved.size(), 2u);
  std::vector<std::string> kept = result.retrieved;
  std::sort(kept.begin(), kept.end());
  EXPECT_EQ(kept, (std::vector<std::string>{"0003.jpg", "0005.jpg"}));
  ASSERT_EQ(result.references.size(), 2u);
  const Eigen::Vector3d query_center = truth_.center();
  for (const ReferenceOutcome& reference : result.references) {
    EXPECT_TRUE(reference.verified) << reference.name;
    EXPECT_GE(reference.verified_inliers, options.rerank.min_inliers);
    EXPECT_GT(reference.median_parallax_deg, 0);
  }
  // Smaller parallax first, and here also the nearer centre.
  EXPECT_LE(result.references[0].median_parallax_deg, result.references[1].median_parallax_deg);
  const auto distance = [&](const std::string& name) {
    return (model.find_image(name)->cam_from_world.center() - query_center).norm();
  };
  EXPECT_LE(distance(result.references[0].name), distance(result.references[1].name));
  EXPECT_TRUE(localization_result_to_json(result)["references"][0].contains("median_parallax_deg"));

  // Without re-ranking: the first two by global similarity, unverified.
  options.rerank.score.reset();
  const LocalizationResult global = original.localize(query("0004.jpg"), options);
  ASSERT_EQ(global.references.size(), 2u);
  EXPECT_GE(global.references[0].retrieval_score, global.references[1].retrieval_score);
  EXPECT_FALSE(global.references[0].verified);
  options.rerank.shortlist = 1;
  EXPECT_THROW(options.check(), Error);
}

TEST_F(LocalizerTest, SameInputsAndSeedGiveTheSamePose) {
  const Localizer canny = localizer("canny");
  LocalizeOptions options;
  options.ransac.seed = 3;
  const LocalizationResult a = canny.localize(query("0003.jpg"), options);
  const LocalizationResult b = canny.localize(query("0003.jpg"), options);
  ASSERT_EQ(a.localized, b.localized);
  EXPECT_EQ(a.cam_from_world.translation, b.cam_from_world.translation);
  EXPECT_EQ(a.num_inliers, b.num_inliers);
}

TEST_F(LocalizerTest, AnyThreadCountGivesTheSameResult) {
  for (const char* method : {"original", "segment"}) {
    const Localizer map = localizer(method);
    for (const PoseSolver solver : {PoseSolver::kE5p1, PoseSolver::kLocalTriangulation}) {
      LocalizeOptions options;
      options.solver = solver;
      const LocalizationResult one = map.localize(query("0004.jpg"), options);
      options.threads = 3;
      const LocalizationResult three = map.localize(query("0004.jpg"), options);
      const std::string label = std::string(method) + " " + pose_solver_name(solver);
      ASSERT_TRUE(one.localized) << label << ": " << one.reason;
      ASSERT_TRUE(three.localized) << label << ": " << three.reason;
      EXPECT_EQ(one.cam_from_world.translation, three.cam_from_world.translation) << label;
      EXPECT_EQ(one.cam_from_world.rotation.coeffs(), three.cam_from_world.rotation.coeffs()) << label;
      EXPECT_EQ(one.num_inliers, three.num_inliers) << label;
      EXPECT_EQ(one.retrieved, three.retrieved) << label;
      ASSERT_EQ(one.references.size(), three.references.size()) << label;
      for (size_t r = 0; r < one.references.size(); ++r) {
        EXPECT_EQ(one.references[r].matches, three.references[r].matches) << label;
        EXPECT_EQ(one.references[r].inliers, three.references[r].inliers) << label;
      }
    }
  }
}

TEST_F(LocalizerTest, UnmatchableQueriesAreNotLocalizedWithAReason) {
  const Localizer original = localizer("original");
  QueryInput blank = query("0004.jpg");
  blank.image = cv::Mat(blank.image.size(), CV_8UC3, cv::Scalar(128, 128, 128));
  const LocalizationResult result = original.localize(blank, {});
  EXPECT_FALSE(result.localized);
  EXPECT_NE(result.reason.find("too few references"), std::string::npos) << result.reason;
  EXPECT_FALSE(localization_result_to_json(result).contains("pose"));
  EXPECT_EQ(localization_result_to_json(result)["reason"], result.reason);
}

TEST_F(LocalizerTest, E5p1TrackRefinementAndGuidedMatchingKeepThePoseAccurate) {
  const Localizer canny = localizer("canny");
  LocalizeOptions plain;
  const LocalizationResult first = canny.localize(query("0004.jpg"), plain);
  ASSERT_TRUE(first.localized) << first.reason;
  LocalizeOptions options;
  options.track_check.refine_pose = true;
  options.track_check.min_agreement = 0.5;
  options.guided.rounds = 1;
  const LocalizationResult result = canny.localize(query("0004.jpg"), options);
  ASSERT_TRUE(result.localized) << result.reason;
  EXPECT_LT(center_distance(result.cam_from_world, truth_), 0.05);
  EXPECT_LT(rotation_distance_deg(result.cam_from_world, truth_), 0.5);
  EXPECT_GE(result.num_tracks_agreeing, 0.5 * result.num_points3D);
  EXPECT_GE(result.num_points3D, options.track_check.min_tracks);
  // Matching along the lines of a good pose finds more matches that agree with it.
  EXPECT_GT(result.num_inliers, first.num_inliers);
  EXPECT_EQ(localization_result_to_json(result)["tracks_agreeing"], result.num_tracks_agreeing);
  // The RANSAC that gave the pose drew at least its minimum of samples, and says so.
  EXPECT_GE(result.ransac.iterations, options.ransac.min_iterations);
  EXPECT_EQ(localization_result_to_json(result)["ransac"]["iterations"], result.ransac.iterations);
  EXPECT_GT(result.ransac.inlier_ratio, 0);
}

TEST_F(LocalizerTest, E5p1PosesWithoutEnoughTriangulatedPointsAreRejected) {
  const Localizer canny = localizer("canny");
  LocalizeOptions options;
  options.track_check.min_agreement = 0.5;
  options.track_check.min_tracks = 1000000;
  const LocalizationResult result = canny.localize(query("0004.jpg"), options);
  EXPECT_FALSE(result.localized);
  EXPECT_NE(result.reason.find("pose rejected"), std::string::npos) << result.reason;
  // The rejected pose is kept for judging the check: here a right pose, rejected only for
  // the impossible number of points asked for.
  ASSERT_TRUE(result.rejected_cam_from_world);
  EXPECT_LT(center_distance(*result.rejected_cam_from_world, truth_), 0.1);

  // A localized query has none.
  options.track_check.min_tracks = 10;
  const LocalizationResult accepted = canny.localize(query("0004.jpg"), options);
  ASSERT_TRUE(accepted.localized) << accepted.reason;
  EXPECT_FALSE(accepted.rejected_cam_from_world);
}

// A tight E5+1 threshold leaves few inliers, and demanding more triangulated points than
// they give rejects the pose; the tracks completed by matching along the pose's epipolar
// lines (points three references agree on) then bring it back, accurate.
TEST_F(LocalizerTest, E5p1TracksCompletedByGuidedMatchingRescueAPoseWithTooFewInlierTracks) {
  const Localizer segment = localizer("segment");
  LocalizeOptions options;
  options.solver = PoseSolver::kE5p1;  // E5+1's own rejection, not LT's pose in its place
  options.max_epipolar_error_px = 0.5;
  // Every completed point counts here, so that the rescue is measured against the
  // inlier tracks' count alone (TrackCheck tests which points count).
  options.track_check.min_epipolar_plane_angle_deg = 0;
  options.guided.tracks = false;
  const LocalizationResult plain = segment.localize(query("0004.jpg"), options);
  ASSERT_TRUE(plain.localized) << plain.reason;
  EXPECT_FALSE(plain.tracks_from_guided_matching);
  EXPECT_FALSE(localization_result_to_json(plain).contains("guided_tracks"));

  options.track_check.min_tracks = plain.num_tracks_checked + 1;
  const LocalizationResult rejected = segment.localize(query("0004.jpg"), options);
  EXPECT_FALSE(rejected.localized);
  EXPECT_NE(rejected.reason.find("query points triangulated"), std::string::npos) << rejected.reason;

  options.guided.tracks = true;
  const LocalizationResult rescued = segment.localize(query("0004.jpg"), options);
  ASSERT_TRUE(rescued.localized) << rescued.reason << " (plain: " << plain.num_tracks_checked << " points)";
  EXPECT_TRUE(rescued.tracks_from_guided_matching);
  EXPECT_EQ(localization_result_to_json(rescued)["guided_tracks"], true);
  EXPECT_GE(rescued.num_tracks_checked, options.track_check.min_tracks);
  EXPECT_GE(rescued.num_tracks_agreeing, 0.5 * rescued.num_tracks_checked);
  EXPECT_LT(center_distance(rescued.cam_from_world, truth_), 0.05);
  EXPECT_LT(rotation_distance_deg(rescued.cam_from_world, truth_), 0.5);
}

// LT's pose competes with the pose from the tracks completed along its epipolar lines
// (points three references agree on): that one is kept when more of its points agree with
// it, and LT's own pose stays when the completed tracks do not pass the track check.
TEST_F(LocalizerTest, LtKeepsThePoseOfTracksCompletedAlongItsEpipolarLinesWhenMorePointsAgree) {
  const Localizer segment = localizer("segment");
  LocalizeOptions options = lt_options(false);
  const LocalizationResult plain = segment.localize(query("0004.jpg"), options);
  ASSERT_TRUE(plain.localized) << plain.reason;
  EXPECT_FALSE(plain.tracks_from_guided_matching);

  options.guided.lt_tracks = true;
  const LocalizationResult completed = segment.localize(query("0004.jpg"), options);
  ASSERT_TRUE(completed.localized) << completed.reason;
  EXPECT_TRUE(completed.tracks_from_guided_matching);
  EXPECT_EQ(localization_result_to_json(completed)["guided_tracks"], true);
  EXPECT_GT(completed.num_tracks_agreeing, plain.num_tracks_agreeing);
  EXPECT_GE(completed.num_tracks_agreeing, 0.5 * completed.num_tracks_checked);
  EXPECT_LT(center_distance(completed.cam_from_world, truth_), 0.05);
  EXPECT_LT(rotation_distance_deg(completed.cam_from_world, truth_), 0.5);

  options.track_check.min_tracks = 1000000;
  const LocalizationResult unchecked = segment.localize(query("0004.jpg"), options);
  ASSERT_TRUE(unchecked.localized) << unchecked.reason;
  EXPECT_FALSE(unchecked.tracks_from_guided_matching);
  EXPECT_TRUE(unchecked.cam_from_world.translation == plain.cam_from_world.translation);

  // Unset, the completion runs where the map's images are obfuscated, not on originals.
  LocalizeOptions automatic;
  automatic.solver = PoseSolver::kLocalTriangulation;
  EXPECT_TRUE(segment.localize(query("0004.jpg"), automatic).tracks_from_guided_matching);
  const LocalizationResult original = localizer("original").localize(query("0004.jpg"), automatic);
  ASSERT_TRUE(original.localized) << original.reason;
  EXPECT_FALSE(original.tracks_from_guided_matching);
  automatic.guided.lt_tracks = true;  // where asked for, on originals too
  EXPECT_TRUE(localizer("original").localize(query("0004.jpg"), automatic).tracks_from_guided_matching);
}

// On wide baselines few of LT's raw matches are right: a pose with fewer than min_inliers
// inliers (but more than chance gives) is answered when the tracks completed along its
// epipolar lines give a pose that passes the track check, and not otherwise.
TEST_F(LocalizerTest, LtAnswersAPoseWithTooFewInliersOnlyWhereItsCompletedTracksSupportIt) {
  const Localizer segment = localizer("segment");
  LocalizeOptions options = lt_options(true);
  const LocalizationResult plain = segment.localize(query("0002.jpg"), options);
  ASSERT_TRUE(plain.localized) << plain.reason;
  ASSERT_TRUE(plain.tracks_from_guided_matching);
  // At the end of the map's path, the completed tracks support the pose with more points
  // than LT's own inliers.
  ASSERT_GT(plain.num_tracks_agreeing, plain.num_inliers);

  options.min_inliers = plain.num_inliers + 1;
  const LocalizationResult few = segment.localize(query("0002.jpg"), options);
  ASSERT_TRUE(few.localized) << few.reason;
  EXPECT_EQ(few.num_inliers, plain.num_inliers);
  EXPECT_TRUE(few.tracks_from_guided_matching);
  EXPECT_LT(center_distance(few.cam_from_world, truth_), 0.05);
  EXPECT_LT(rotation_distance_deg(few.cam_from_world, truth_), 0.5);

  options.guided.lt_tracks = false;
  const LocalizationResult uncompleted = segment.localize(query("0002.jpg"), options);
  EXPECT_FALSE(uncompleted.localized);
  EXPECT_NE(uncompleted.reason.find("too few inliers"), std::string::npos) << uncompleted.reason;

  options.guided.lt_tracks = true;
  options.track_check.min_tracks = 1000000;
  const LocalizationResult unsupported = segment.localize(query("0002.jpg"), options);
  EXPECT_FALSE(unsupported.localized);
  EXPECT_NE(unsupported.reason.find("too few inliers"), std::string::npos) << unsupported.reason;
  EXPECT_NE(unsupported.reason.find("found no pose that passes the track check"), std::string::npos)
      << unsupported.reason;
  EXPECT_EQ(unsupported.confidence, 0.0);
}

// With 200 matches per pair, LT's own pose of 0004 is far enough off that the pose of the
// tracks completed along its lines does not win; a second round, along the lines of that
// pose, completes tracks whose pose does.
TEST_F(LocalizerTest, LtCompletesTracksAgainAlongTheLinesOfAFirstCompletedPoseThatDidNotWin) {
  LocalizeOptions options = lt_options(true);
  options.matching.matches_per_pair = 200;
  const LocalizationResult result = localizer("segment").localize(query("0004.jpg"), options);
  ASSERT_TRUE(result.localized) << result.reason;
  EXPECT_TRUE(result.tracks_from_guided_matching);
  EXPECT_GE(result.num_tracks_agreeing, 0.5 * result.num_tracks_checked);
  EXPECT_LT(center_distance(result.cam_from_world, truth_), 0.05);
  EXPECT_LT(rotation_distance_deg(result.cam_from_world, truth_), 0.5);
}

// The default e5p1+lt: a query whose E5+1 pose fails (here: an epipolar threshold no
// match meets) is localized by LT when LT's pose passes the same track check, and the
// result says which solver gave it; `e5p1` alone keeps E5+1's answer.
TEST_F(LocalizerTest, E5p1ThenLtLocalizesWhatE5p1RejectsWhenLtPassesTheTrackCheck) {
  const Localizer segment = localizer("segment");
  LocalizeOptions options;
  EXPECT_EQ(options.solver, PoseSolver::kE5p1ThenLt);
  const LocalizationResult normal = segment.localize(query("0004.jpg"), options);
  ASSERT_TRUE(normal.localized) << normal.reason;
  EXPECT_EQ(normal.solver, PoseSolver::kE5p1);  // E5+1's pose stands: LT is not asked
  EXPECT_TRUE(normal.solver_fallback.empty());
  EXPECT_GT(normal.confidence, 0.0);
  EXPECT_LE(normal.confidence, 1.0);

  // At 1e-4 px E5+1 keeps little more than the exact matches of its sample: the paper's
  // six, too few. (With the scale by consensus the votes that fix each scale are exact
  // too, and they can add up to min_inliers.)
  options.max_epipolar_error_px = 1e-4;
  options.e5p1_scale = QueryScale::kSampled;
  options.solver = PoseSolver::kE5p1;
  const LocalizationResult rejected = segment.localize(query("0004.jpg"), options);
  ASSERT_FALSE(rejected.localized);
  EXPECT_EQ(rejected.confidence, 0.0);

  options.solver = PoseSolver::kE5p1ThenLt;
  const LocalizationResult result = segment.localize(query("0004.jpg"), options);
  ASSERT_TRUE(result.localized) << result.reason;
  EXPECT_EQ(result.solver, PoseSolver::kLocalTriangulation);
  EXPECT_EQ(result.solver_fallback, "lt (e5p1: " + rejected.reason + ")");
  const nlohmann::json json = localization_result_to_json(result);
  EXPECT_EQ(json["fallback"], result.solver_fallback);
  EXPECT_EQ(json["solver"], "lt");
  EXPECT_EQ(json["confidence"], result.confidence);
  EXPECT_GE(result.num_tracks_checked, options.track_check.min_tracks);
  EXPECT_GE(result.num_tracks_agreeing, options.track_check.min_agreement * result.num_tracks_checked);
  EXPECT_LT(center_distance(result.cam_from_world, truth_), 0.05);
  EXPECT_LT(rotation_distance_deg(result.cam_from_world, truth_), 0.5);
  int inliers = 0;
  for (const ReferenceOutcome& reference : result.references) inliers += reference.inliers;
  EXPECT_GE(inliers, result.num_inliers);  // LT's inliers, one per reference a point is seen in

  // LT's pose must pass the check E5+1's had to: with more points required than there
  // are, nothing is answered, and the reason gives both solvers' failures.
  options.track_check.min_tracks = result.num_tracks_checked + 1;
  const LocalizationResult neither = segment.localize(query("0004.jpg"), options);
  EXPECT_FALSE(neither.localized);
  EXPECT_NE(neither.reason.find("; lt: track check: "), std::string::npos) << neither.reason;
}

// The position test moves a pose by the step between its two nearest references
// (TrackCheck tests the street it is for), so a query photographed where a reference was
// (here: that reference itself, left in the map) is placed like a left-out one.
TEST_F(LocalizerTest, AQueryTakenWhereAReferenceWasIsPlacedByTheStepOfTheMap) {
  const Localizer segment = localizer("segment");
  QueryInput at_reference = query("0004.jpg");
  at_reference.exclude_reference.clear();
  LocalizeOptions options;
  options.solver = PoseSolver::kE5p1;
  ASSERT_TRUE(options.track_check.position_test);
  const LocalizationResult result = segment.localize(at_reference, options);
  ASSERT_TRUE(result.localized) << result.reason;
  EXPECT_LT(center_distance(result.cam_from_world, truth_), 0.05);
  EXPECT_LT(rotation_distance_deg(result.cam_from_world, truth_), 0.5);
  const nlohmann::json json = localization_result_to_json(result);
  ASSERT_TRUE(json.contains("tracks_placing")) << json.dump();
  EXPECT_GE(json["tracks_placing"].get<int>(), options.track_check.min_tracks);
  EXPECT_LE(json["tracks_placing"].get<int>(), json["tracks_agreeing"].get<int>());
}

TEST_F(LocalizerTest, BadInputsAreErrors) {
  const Localizer original = localizer("original");
  QueryInput wrong_camera = query("0004.jpg");
  wrong_camera.camera = wrong_camera.camera.scaled(0.5);
  EXPECT_THROW(original.localize(wrong_camera, {}), Error);
  LocalizeOptions bad;
  bad.top_k = 0;
  EXPECT_THROW(original.localize(query("0004.jpg"), bad), Error);
  for (auto spoil : {+[](LocalizeOptions& o) { o.guided.rounds = -1; },
                     +[](LocalizeOptions& o) { o.guided.matching.ratio = 1.5; },
                     +[](LocalizeOptions& o) { o.guided.matching.max_epipolar_distance_px = 0; },
                     +[](LocalizeOptions& o) { o.track_check.min_agreement = 1.5; },
                     +[](LocalizeOptions& o) { o.track_check.min_tracks = 0; },
                     +[](LocalizeOptions& o) { o.ransac.min_iterations = -1; },
                     +[](LocalizeOptions& o) { o.ransac.max_iterations = 0; }}) {
    LocalizeOptions spoiled;
    spoil(spoiled);
    EXPECT_THROW(original.localize(query("0004.jpg"), spoiled), Error);
  }
  EXPECT_THROW(Localizer(dir_ / "absent.obscura", {}), Error);
  EXPECT_THROW(Localizer(dir_ / "model" / "cameras.txt", {}), Error);
}

// Segment borders (fountain-P11, SIFT): the map keeps the label maps, and the centroid
// matches of corresponding segments refine the pose without taking it far from the truth.
TEST_F(LocalizerTest, SegmentRefinementUsesCentroidMatchesOfStoredLabelMaps) {
  MapDatabase map = MapDatabase::open(dir_ / "segment.obscura");
  for (const MapReference& reference : map.read_references(false)) EXPECT_FALSE(reference.labels.empty()) << reference.name;
  MapDatabase original_map = MapDatabase::open(dir_ / "original.obscura");
  for (const MapReference& reference : original_map.read_references(false)) EXPECT_TRUE(reference.labels.empty());

  const Localizer segment = localizer("segment");
  for (const PoseRefinement refine : {PoseRefinement::kSegments, PoseRefinement::kSegmentsAndFeatures}) {
    LocalizeOptions options;
    options.refinement.method = refine;
    const LocalizationResult result = segment.localize(query("0004.jpg"), options);
    ASSERT_TRUE(result.localized) << result.reason;
    ASSERT_TRUE(result.unrefined_cam_from_world.has_value());
    ASSERT_TRUE(result.refinement.has_value());
    const RefinementReport& report = *result.refinement;
    EXPECT_EQ(report.method, refine);
    EXPECT_TRUE(report.applied);
    EXPECT_GE(report.centroid_matches, 10);
    EXPECT_GE(report.centroid_inliers, 6);
    EXPECT_TRUE(report.skipped.empty()) << report.skipped;
    const nlohmann::json info = localization_result_to_json(result)["refinement"];
    EXPECT_EQ(info["method"], pose_refinement_name(refine));
    EXPECT_EQ(info["applied"], true);
    EXPECT_EQ(info["centroid_matches"], report.centroid_matches);
    EXPECT_EQ(info["centroid_inliers"], report.centroid_inliers);
    EXPECT_FALSE(info.contains("skipped"));
    // The refinement moves the pose but stays near the truth. A dozen centroid matches
    // alone constrain it less well than the feature inliers (see docs/completeness.md):
    // centimetres become decimetres; added to the feature inliers they change little.
    const bool alone = refine == PoseRefinement::kSegments;
    EXPECT_GT(center_distance(result.cam_from_world, *result.unrefined_cam_from_world), 0);
    EXPECT_LT(center_distance(result.cam_from_world, truth_), alone ? 0.6 : 0.1) << pose_refinement_name(refine);
    EXPECT_LT(rotation_distance_deg(result.cam_from_world, truth_), alone ? 4.0 : 1.0) << pose_refinement_name(refine);
    // The covariance was of the points' pose, which the refinement moved.
    EXPECT_FALSE(result.uncertainty) << pose_refinement_name(refine);
  }

  // Without refinement nothing about it is reported.
  const LocalizationResult plain = segment.localize(query("0004.jpg"), {});
  EXPECT_FALSE(plain.unrefined_cam_from_world.has_value());
  EXPECT_FALSE(localization_result_to_json(plain).contains("refinement"));
  EXPECT_TRUE(plain.uncertainty);
}

TEST_F(LocalizerTest, SegmentRefinementWithoutSegmentsIsSkippedWithAReason) {
  LocalizeOptions options;
  options.refinement.method = PoseRefinement::kSegments;
  const LocalizationResult result = localizer("original").localize(query("0004.jpg"), options);
  ASSERT_TRUE(result.localized) << result.reason;
  ASSERT_TRUE(result.refinement.has_value());
  EXPECT_FALSE(result.refinement->applied);
  EXPECT_NE(result.refinement->skipped.find("no segment labels"), std::string::npos);
  EXPECT_EQ(localization_result_to_json(result)["refinement"]["skipped"], result.refinement->skipped);
  ASSERT_TRUE(result.unrefined_cam_from_world.has_value());
  EXPECT_EQ(center_distance(result.cam_from_world, *result.unrefined_cam_from_world), 0);

  EXPECT_EQ(parse_pose_refinement("segments+features"), PoseRefinement::kSegmentsAndFeatures);
  EXPECT_THROW(parse_pose_refinement("centroids"), Error);
  options.refinement.max_error_px = 0;
  EXPECT_THROW(localizer("original").localize(query("0004.jpg"), options), Error);
}

}  // namespace
}  // namespace obscura
