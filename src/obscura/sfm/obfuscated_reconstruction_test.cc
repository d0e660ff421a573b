// COLMAP on fountain-P11 (all 11 images, SIFT at 512 px so each run stays well under a
// minute on two cores): original and Canny-edge images reconstruct, and their poses
// agree with the ground truth after a similarity alignment. (COLMAP's SIFT finds no
// initial pair on segment borders; the paper reconstructs those with learned features.)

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

  ModelAlignment reconstruct(const std::string& method, ColmapRunSummary* summary) {
    const fs::path dir = testing::temp_dir("sfm_" + method);
    ObfuscatedSfmOptions options;
    options.images_dir = testing::fountain_dir() / "images";
    options.obfuscation.method = method;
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
  ColmapRunSummary summary;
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
  ColmapRunSummary summary;
  const ModelAlignment alignment = reconstruct("canny", &summary);
  EXPECT_GE(summary.registered, 9);
  EXPECT_GE(alignment.alignment.num_inliers, 9);
  EXPECT_LT(alignment.median_position_error, 0.25) << alignment.to_json().dump(2);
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
  EXPECT_FALSE(fs::exists(dir / "out"));
}

}  // namespace
}  // namespace obscura
