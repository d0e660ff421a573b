#include "obscura/localization/batch_localization.h"

#include <gtest/gtest.h>

#include "obscura/io/image_codec.h"
#include "obscura/io/pose_file.h"
#include "obscura/testing/small_maps.h"
#include "obscura/testing/testing.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

// The small fountain's three left-out images under a subfolder (names as hloc lists them)
// and a blank image that cannot be localized, against its original-photo map.
class BatchLocalizationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    OBSCURA_REQUIRE_DATA();
    OBSCURA_REQUIRE_MODELS();
    const testing::SmallFountain& scene = testing::small_fountain();
    dir_ = testing::temp_dir("batch_localization");
    fs::create_directories(dir_ / "images" / "day");
    for (const std::string& name : scene.queries) {
      fs::copy_file(scene.image(name), dir_ / "images" / "day" / name);
      queries_.push_back({"day/" + name, scene.camera(name), static_cast<int>(queries_.size()) + 1});
    }
    const Camera camera = scene.camera(scene.queries[0]);
    write_image(dir_ / "images" / "blank.png", cv::Mat(camera.height, camera.width, CV_8UC3, cv::Scalar::all(128)),
                ImageFormat::png);
    queries_.push_back({"blank.png", camera, 4});
    options_.images_dir = dir_ / "images";
  }

  Localizer localizer() const {
    return Localizer(testing::small_fountain().map("original"), {testing::shared_models_dir(), std::nullopt});
  }

  fs::path dir_;
  std::vector<ListedQuery> queries_;
  BatchLocalizationOptions options_;
};

TEST_F(BatchLocalizationTest, EveryQueryInListOrderWithTheTopReferencePoseWhenNotLocalized) {
  const Localizer map = localizer();
  options_.fallback = FallbackPose::kTopReference;
  size_t last_done = 0;
  const std::vector<BatchQueryResult> results =
      localize_batch(map, queries_, options_, [&](size_t done, size_t total) {
        EXPECT_EQ(total, 4u);
        last_done = done;
      });
  EXPECT_EQ(last_done, 4u);
  ASSERT_EQ(results.size(), 4u);
  const testing::SmallFountain& scene = testing::small_fountain();
  // 0005 lies between references on both sides.
  EXPECT_EQ(results[0].name, "day/0005.jpg");
  ASSERT_TRUE(results[0].result.localized) << results[0].result.reason;
  EXPECT_LT(center_distance(results[0].result.cam_from_world, scene.cam_from_world("0005.jpg")), 0.1);
  EXPECT_TRUE(results[0].fallback_reference.empty());
  // Kept for every query of a batch: the inliers, not every match's pixels.
  ASSERT_FALSE(results[0].result.references.empty());
  for (const ReferenceOutcome& reference : results[0].result.references) {
    EXPECT_TRUE(reference.matched_points.empty()) << reference.name;
    EXPECT_GT(reference.matches, 0) << reference.name;
  }
  EXPECT_GT(results[0].result.num_inliers, 0);
  ASSERT_TRUE(results[0].written_pose);
  EXPECT_EQ(results[0].written_pose->translation, results[0].result.cam_from_world.translation);

  const BatchQueryResult& blank = results[3];
  EXPECT_EQ(blank.name, "blank.png");
  EXPECT_FALSE(blank.result.localized);
  EXPECT_FALSE(blank.result.reason.empty());
  ASSERT_FALSE(blank.result.retrieved.empty());
  EXPECT_EQ(blank.fallback_reference, blank.result.retrieved.front());
  ASSERT_TRUE(blank.written_pose);
  EXPECT_EQ(blank.written_pose->translation, scene.cam_from_world(blank.fallback_reference).translation);

  // Without the fallback, what is not localized gets no pose; results.txt has the rest in list order.
  options_.fallback = FallbackPose::kNone;
  options_.jobs = 2;
  const std::vector<BatchQueryResult> plain = localize_batch(map, queries_, options_);
  EXPECT_FALSE(plain[3].written_pose);
  for (size_t i = 0; i < 3; ++i) {
    ASSERT_EQ(plain[i].result.localized, results[i].result.localized) << plain[i].name;
    // Seeds follow the names, not the threads.
    if (plain[i].result.localized) {
      EXPECT_EQ(plain[i].written_pose->translation, results[i].written_pose->translation);
    }
  }
  write_batch_poses(dir_ / "results.txt", plain);
  const std::vector<NamedPose> written = read_pose_file(dir_ / "results.txt");
  std::vector<std::string> expected;
  for (const BatchQueryResult& query : plain) {
    if (query.result.localized) expected.push_back(query.name);
  }
  ASSERT_EQ(written.size(), expected.size());
  for (size_t i = 0; i < written.size(); ++i) EXPECT_EQ(written[i].name, expected[i]);

  const nlohmann::json json = batch_results_to_json(results);
  EXPECT_EQ(json["queries"], 4);
  EXPECT_EQ(json["fallback"], 1);
  EXPECT_EQ(json["per_query"][3]["fallback_reference"], blank.fallback_reference);
  EXPECT_FALSE(json["per_query"][3]["localized"].get<bool>());
}

TEST_F(BatchLocalizationTest, AQueryThatDoesNotFitItsCameraIsNotLocalizedWithoutStoppingTheOthers) {
  queries_[1].camera = queries_[1].camera.scaled(2.0);
  const std::vector<BatchQueryResult> results = localize_batch(localizer(), queries_, options_);
  EXPECT_FALSE(results[1].result.localized);
  EXPECT_NE(results[1].result.reason.find("but the camera is"), std::string::npos) << results[1].result.reason;
  EXPECT_TRUE(results[0].result.localized) << results[0].result.reason;
}

TEST_F(BatchLocalizationTest, AMissingImageStopsTheBatchBeforeAnyWork) {
  queries_.push_back({"day/absent.jpg", queries_[0].camera, 7});
  size_t calls = 0;
  const std::string error = testing::error_of(
      [&] { localize_batch(localizer(), queries_, options_, [&](size_t, size_t) { ++calls; }); });
  EXPECT_NE(error.find("query list line 7: no image day/absent.jpg"), std::string::npos) << error;
  EXPECT_EQ(calls, 0u);
  options_.jobs = 0;
  EXPECT_NE(testing::error_of([&] { check_batch_queries(queries_, options_); }).find("jobs"), std::string::npos);
}

}  // namespace
}  // namespace obscura
