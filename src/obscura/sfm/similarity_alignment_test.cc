#include "obscura/sfm/similarity_alignment.h"

#include <gtest/gtest.h>

#include "obscura/io/colmap_model.h"
#include "obscura/testing/scenes.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

Similarity3d example_transform() {
  Similarity3d t;
  t.scale = 0.37;
  t.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()));
  t.translation = Eigen::Vector3d(4, -2, 7);
  return t;
}

std::vector<Eigen::Vector3d> random_points(int n, uint64_t seed) {
  Random random(seed);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) points.emplace_back(random.uniform(-5, 5), random.uniform(-5, 5), random.uniform(-1, 1));
  return points;
}

TEST(SimilarityAlignment, UmeyamaRecoversAnExactTransform) {
  const Similarity3d truth = example_transform();
  const std::vector<Eigen::Vector3d> source = random_points(6, 1);
  std::vector<Eigen::Vector3d> target;
  for (const Eigen::Vector3d& p : source) target.push_back(truth * p);
  Similarity3d estimate;
  ASSERT_TRUE(umeyama_similarity(source, target, &estimate));
  EXPECT_NEAR(estimate.scale, truth.scale, 1e-12);
  EXPECT_NEAR(estimate.rotation.angularDistance(truth.rotation), 0, 1e-10);
  EXPECT_NEAR((estimate.translation - truth.translation).norm(), 0, 1e-10);

  // Collinear points leave a rotation free; fewer than three are not enough.
  const std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}};
  EXPECT_FALSE(umeyama_similarity(line, line, &estimate));
  EXPECT_FALSE(umeyama_similarity({source[0], source[1]}, {target[0], target[1]}, &estimate));
}

TEST(SimilarityAlignment, RansacIgnoresOutliers) {
  const Similarity3d truth = example_transform();
  const std::vector<Eigen::Vector3d> source = random_points(30, 2);
  std::vector<Eigen::Vector3d> target;
  Random noise(3);
  for (const Eigen::Vector3d& p : source) {
    target.push_back(truth * p + 0.001 * Eigen::Vector3d(noise.normal(), noise.normal(), noise.normal()));
  }
  // A third of the cameras were placed wrongly by the reconstruction.
  for (int i = 0; i < 10; ++i) target[3 * i] += Eigen::Vector3d(noise.uniform(-3, 3), noise.uniform(-3, 3), 2.0);
  SimilarityAlignmentOptions options;
  options.seed = 5;
  const SimilarityAlignment alignment = align_points(source, target, options);
  EXPECT_EQ(alignment.num_inliers, 20);
  for (int i = 0; i < 30; ++i) EXPECT_EQ(alignment.inliers[i], i % 3 != 0) << i;
  EXPECT_NEAR(alignment.transform.scale, truth.scale, 1e-3);
  EXPECT_LT(alignment.transform.rotation.angularDistance(truth.rotation), 1e-3);
  // The plain least-squares fit on everything is pulled off by the outliers.
  Similarity3d least_squares;
  ASSERT_TRUE(umeyama_similarity(source, target, &least_squares));
  EXPECT_GT((least_squares.translation - truth.translation).norm(), 10 * (alignment.transform.translation - truth.translation).norm());
  // Same seed, same answer.
  const SimilarityAlignment again = align_points(source, target, options);
  EXPECT_EQ(again.inliers, alignment.inliers);
  EXPECT_EQ(again.transform.scale, alignment.transform.scale);
}

TEST(SimilarityAlignment, BadInputIsRefused) {
  const std::vector<Eigen::Vector3d> two = {{0, 0, 0}, {1, 0, 0}};
  EXPECT_THROW(align_points(two, two, {}), Error);
  EXPECT_THROW(align_points(random_points(4, 1), random_points(5, 1), {}), Error);
  const std::vector<Eigen::Vector3d> same(5, Eigen::Vector3d(1, 2, 3));
  EXPECT_THROW(align_points(same, same, {}), Error);
  SimilarityAlignmentOptions options;
  options.relative_threshold = 0;
  EXPECT_THROW(options.check(), Error);
}

// Ground-truth poses of fountain-P11 moved into an arbitrary frame (as an SfM model is),
// one camera displaced: aligning them back recovers every other pose exactly.
TEST(SimilarityAlignment, AlignsAMovedModelBackToFountainGroundTruth) {
  OBSCURA_REQUIRE_DATA();
  const ColmapModel truth = read_colmap_model(testing::fountain_dir() / "sparse");
  ASSERT_EQ(truth.images.size(), 11u);
  const Similarity3d to_sfm = example_transform();
  ColmapModel sfm = transform_model(truth, to_sfm);
  ColmapImage& displaced = sfm.images.begin()->second;
  const std::string displaced_name = displaced.name;
  displaced.cam_from_world = Rigid3d::from_center(displaced.cam_from_world.rotation_matrix(),
                                                  displaced.cam_from_world.center() + Eigen::Vector3d(0.5, 0, 0));
  sfm.images.erase(std::prev(sfm.images.end()));  // one image not registered

  const ModelAlignment alignment = align_model(sfm, truth, {});
  ASSERT_EQ(alignment.images.size(), 10u);
  ASSERT_EQ(alignment.missing.size(), 1u);
  EXPECT_NEAR(alignment.alignment.transform.scale, 1 / to_sfm.scale, 1e-9);
  for (const AlignedImageError& image : alignment.images) {
    if (image.name == displaced_name) {
      EXPECT_FALSE(image.inlier);
      EXPECT_NEAR(image.position_error, 0.5 / to_sfm.scale, 1e-6);
      continue;
    }
    EXPECT_TRUE(image.inlier) << image.name;
    EXPECT_LT(image.position_error, 1e-9) << image.name;
    EXPECT_LT(image.orientation_error_deg, 1e-6) << image.name;
  }
  EXPECT_LT(alignment.median_position_error, 1e-9);

  // The moved model, transformed back, holds the ground-truth poses.
  const ColmapModel back = transform_model(sfm, alignment.alignment.transform);
  for (const auto& [id, image] : back.images) {
    if (image.name == displaced_name) continue;
    const ColmapImage& original = *truth.find_image(image.name);
    EXPECT_LT(center_distance(image.cam_from_world, original.cam_from_world), 1e-9);
    EXPECT_LT(rotation_distance_deg(image.cam_from_world, original.cam_from_world), 1e-6);
  }
}

}  // namespace
}  // namespace obscura
