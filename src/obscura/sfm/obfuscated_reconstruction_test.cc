// COLMAP on fountain-P11 (all 11 images, COLMAP's SIFT at 512 px so each run stays well
// under a minute on two cores): original and Canny-edge images reconstruct, and their
// poses agree with the ground truth after a similarity alignment. Segment borders, where
// COLMAP's SIFT finds no initial pair, reconstruct from Obscura's own features and
// matches imported into COLMAP's database (a 5-image subset, features at 800 px).

#include "obscura/sfm/obfuscated_reconstruction.h"

#include <gtest/gtest.h>

#include "obscura/io/colmap_model.h"
#include "obscura/sfm/similarity_alignment.h"
#include "obscura/testing/scenes.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"
#include "obscura/util/subprocess.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

class ObfuscatedReconstructionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    OBSCURA_REQUIRE_DATA();
    OBSCURA_REQUIRE_MODELS();
    if (find_executable("colmap").empty()) GTEST_SKIP() << "colmap is not installed (Debian package colmap)";
  }

  ModelAlignment reconstruct(const std::string& method, ObfuscatedSfmSummary* summary) {
    const fs::path dir = testing::temp_dir("sfm_" + method);
    ObfuscatedSfmOptions options;
    options.images_dir = testing::fountain_dir() / "images";
    options.obfuscation.method = method;
    options.feature_source = "colmap";
    options.colmap.camera_model = "PINHOLE";
    options.colmap.single_camera = true;
    // The calibration, as a device that took the photos knows it.
    options.colmap.camera_params = "1379.74,1382.08,760.595,503.655";
    options.colmap.max_image_size = 512;
    options.colmap.max_num_features = 1500;
    options.colmap.threads = 2;
    options.workspace = dir / "work";
    options.models_dir = testing::shared_models_dir();
    options.jobs = 2;
    *summary = reconstruct_obfuscated(options, dir / "sparse");
    const ColmapModel model = read_colmap_model(dir / "sparse");
    EXPECT_EQ(model.images.size(), static_cast<size_t>(summary->registered));
    // The obfuscated images, never the photos, were what COLMAP saw.
    EXPECT_TRUE(fs::exists(dir / "work" / "images" / "0000.jpg.png"));
    return align_model(model, read_colmap_model(testing::fountain_dir() / "sparse"), {});
  }
};

TEST_F(ObfuscatedReconstructionTest, OriginalImagesReconstructToGroundTruth) {
  ObfuscatedSfmSummary summary;
  const ModelAlignment alignment = reconstruct("original", &summary);
  EXPECT_EQ(summary.images, 11);
  EXPECT_EQ(summary.matcher, "exhaustive");
  EXPECT_EQ(summary.registered, 11);
  EXPECT_TRUE(alignment.missing.empty());
  EXPECT_EQ(alignment.alignment.num_inliers, 11);
  // An 8 m camera path: centimetre positions, sub-degree orientations.
  EXPECT_LT(alignment.median_position_error, 0.05) << alignment.to_json().dump(2);
  EXPECT_LT(alignment.median_orientation_error_deg, 0.2) << alignment.to_json().dump(2);
  for (const AlignedImageError& image : alignment.images) EXPECT_LT(image.position_error, 0.2) << image.name;
}

TEST_F(ObfuscatedReconstructionTest, CannyEdgeImagesReconstructToo) {
  ObfuscatedSfmSummary summary;
  const ModelAlignment alignment = reconstruct("canny", &summary);
  EXPECT_GE(summary.registered, 9);
  EXPECT_GE(alignment.alignment.num_inliers, 9);
  EXPECT_LT(alignment.median_position_error, 0.25) << alignment.to_json().dump(2);
  EXPECT_LT(alignment.median_orientation_error_deg, 2.0) << alignment.to_json().dump(2);
}

// Five neighbouring fountain images as segment borders: with the default feature source
// the two-valued images go through Obscura's features and matcher into COLMAP's
// database, COLMAP verifies and maps them, and the poses agree with the ground truth.
TEST_F(ObfuscatedReconstructionTest, SegmentBordersReconstructFromObscuraMatches) {
  const fs::path dir = testing::temp_dir("sfm_segment");
  const std::vector<std::string> names = {"0003.jpg", "0004.jpg", "0005.jpg", "0006.jpg", "0007.jpg"};
  fs::create_directories(dir / "photos");
  for (const std::string& name : names) fs::copy_file(testing::fountain_dir() / "images" / name, dir / "photos" / name);
  ObfuscatedSfmOptions options;
  options.images_dir = dir / "photos";
  options.obfuscation.method = "segment";
  options.features.params = Params(std::map<std::string, std::string>{{"max_size", "800"}});
  options.colmap.camera_model = "PINHOLE";
  options.colmap.single_camera = true;
  options.colmap.camera_params = "1379.74,1382.08,760.595,503.655";
  options.colmap.fix_intrinsics = true;
  // One thread: COLMAP's seed is fixed, but its threads' order is not; with two, a loaded
  // machine once gave a median rotation error of 2.11 deg against the bound of 2.
  options.colmap.threads = 1;
  options.workspace = dir / "work";
  options.models_dir = testing::shared_models_dir();
  options.jobs = 2;
  const ObfuscatedSfmSummary summary = reconstruct_obfuscated(options, dir / "sparse");
  EXPECT_EQ(summary.feature_source, "obscura");
  EXPECT_EQ(summary.matcher, "imported");
  EXPECT_NE(summary.features.find("sift:"), std::string::npos) << summary.features;
  EXPECT_EQ(summary.pairs, 10);  // every pair of 5
  // What the database held: each image's keypoints, the matches of all 10 pairs, and
  // COLMAP's verification of (at least) the neighbouring ones.
  EXPECT_EQ(summary.database.images, 5);
  EXPECT_EQ(summary.database.cameras, 1);
  EXPECT_GT(summary.database.keypoints, 5 * 500);
  EXPECT_EQ(summary.database.matched_pairs, 10);
  EXPECT_GE(summary.database.verified_pairs, 4);
  EXPECT_GT(summary.database.inlier_matches, 4 * 50);
  EXPECT_EQ(summary.registered, 5);

  const ColmapModel model = read_colmap_model(dir / "sparse");
  ASSERT_EQ(model.images.size(), 5u);
  const ModelAlignment alignment = align_model(model, read_colmap_model(testing::fountain_dir() / "sparse"), {});
  EXPECT_EQ(alignment.images.size(), 5u);
  EXPECT_LT(alignment.median_position_error, 0.10) << alignment.to_json().dump(2);
  EXPECT_LT(alignment.median_orientation_error_deg, 2.0) << alignment.to_json().dump(2);
}

TEST_F(ObfuscatedReconstructionTest, BadInputIsRefusedBeforeAnyWork) {
  const fs::path dir = testing::temp_dir("sfm_bad");
  ObfuscatedSfmOptions options;
  options.images_dir = dir / "missing";
  options.workspace = dir / "work";
  options.obfuscation.method = "original";
  EXPECT_THROW(reconstruct_obfuscated(options, dir / "out"), Error);
  options.images_dir = testing::fountain_dir() / "images";
  options.obfuscation.method = "no-such-method";
  EXPECT_THROW(reconstruct_obfuscated(options, dir / "out"), Error);
  options.obfuscation.method = "segment";
  options.feature_source = "sift";
  EXPECT_NE(testing::error_of([&] { reconstruct_obfuscated(options, dir / "out"); }).find("--sfm-features"),
            std::string::npos);
  options.feature_source = "obscura";
  options.features.extractor = "no-such-extractor";
  EXPECT_THROW(reconstruct_obfuscated(options, dir / "out"), Error);
  EXPECT_FALSE(fs::exists(dir / "work" / "images"));  // refused before the obfuscation
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace
}  // namespace obscura
