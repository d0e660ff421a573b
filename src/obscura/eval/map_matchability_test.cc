#include "obscura/eval/map_matchability.h"

#include <cmath>

#include <gtest/gtest.h>

#include "obscura/io/colmap_model.h"
#include "obscura/map/map_builder.h"
#include "obscura/testing/small_maps.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

const ReferenceMatchability& find(const MapMatchability& result, const std::string& name) {
  for (const ReferenceMatchability& reference : result.references) {
    if (reference.name == name) return reference;
  }
  throw std::runtime_error("no reference " + name);
}

TEST(MapMatchability, EveryReferenceOfAPhotoMapMatchesItsNeighbours) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  const LoadedMap map(testing::small_fountain().map("original"), testing::shared_models_dir());
  MapMatchabilityOptions options;
  options.neighbours = 2;
  size_t reported = 0, last_total = 0;
  const MapMatchability result = map_matchability(map, LocalizeOptions{}, options, [&](size_t done, size_t total) {
    EXPECT_EQ(done, reported + 1);
    reported = done;
    last_total = total;
  });
  ASSERT_EQ(result.references.size(), map.references.size());
  EXPECT_EQ(result.matchable(), static_cast<int>(map.references.size()));
  EXPECT_EQ(result.matchable_share(), 1.0);
  EXPECT_EQ(result.min_inliers, LocalizeOptions{}.min_inliers);
  EXPECT_EQ(reported, last_total);
  EXPECT_GT(last_total, 0u);
  for (const ReferenceMatchability& reference : result.references) {
    ASSERT_EQ(reference.neighbours.size(), 2u) << reference.name;
    // Nearest centres first, and never the reference itself.
    const auto centre = [&](const std::string& name) {
      return map.references[map.index_of.at(name)].cam_from_world.center();
    };
    const Eigen::Vector3d own = centre(reference.name);
    EXPECT_LE((centre(reference.neighbours[0].name) - own).norm(), (centre(reference.neighbours[1].name) - own).norm());
    for (const NeighbourMatches& neighbour : reference.neighbours) {
      EXPECT_NE(neighbour.name, reference.name);
      EXPECT_LE(neighbour.agreeing, neighbour.matches);
      EXPECT_LT(neighbour.by_chance, 0.2 * neighbour.agreeing) << reference.name << " " << neighbour.name;
    }
    EXPECT_GE(reference.best_beyond_chance, LocalizeOptions{}.min_inliers) << reference.name;
  }
  const nlohmann::json json = map_matchability_json(result);
  EXPECT_EQ(json["matchable"], result.matchable());
  EXPECT_TRUE(json["unmatchable"].empty());
  EXPECT_EQ(json["per_reference"].size(), map.references.size());
  EXPECT_EQ(json["per_reference"][0]["neighbours"].size(), 2u);
}

// A reference whose stored pose is wrong has no matches that agree with it: the check
// marks it, and only it, as it would mark a place where the obfuscation does not match.
TEST(MapMatchability, AReferenceWhoseMatchesDisagreeWithItsPoseIsUnmatchable) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  const testing::SmallFountain& scene = testing::small_fountain();
  const fs::path dir = testing::temp_dir("map_matchability");
  ColmapModel model = read_colmap_model(scene.model_dir);
  const std::string tilted = "0004.jpg";
  for (auto& [id, image] : model.images) {
    if (image.name != tilted) continue;
    // Tilted 5 degrees about its own centre: the centre, and so every reference's
    // neighbours, stay, and its points move across the (near horizontal) epipolar lines by
    // some 30 px (f = 345 px). A pan would move them along the lines, which the epipolar
    // geometry of a sideways baseline does not see.
    const Eigen::Vector3d centre = image.cam_from_world.center();
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(5.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
    image.cam_from_world = Rigid3d::from_center(turn * image.cam_from_world.rotation.toRotationMatrix(), centre);
  }
  write_colmap_text(model, dir / "model");
  MapBuildOptions build = scene.map_options("original");
  build.model_dir = dir / "model";
  build_map(build, dir / "map.obscura");

  const LoadedMap map(dir / "map.obscura", testing::shared_models_dir());
  MapMatchabilityOptions options;
  options.threads = 2;
  const MapMatchability result = map_matchability(map, LocalizeOptions{}, options);
  EXPECT_FALSE(find(result, tilted).matchable);
  EXPECT_LT(find(result, tilted).best_beyond_chance, 6);
  EXPECT_EQ(result.matchable(), static_cast<int>(map.references.size()) - 1);
  EXPECT_EQ(map_matchability_json(result)["unmatchable"], nlohmann::json::array({tilted}));

  // The same judgement on one thread.
  options.threads = 1;
  EXPECT_EQ(map_matchability_json(map_matchability(map, LocalizeOptions{}, options)), map_matchability_json(result));
}

TEST(MapMatchability, BadOptionsAreErrorsNamingTheField) {
  MapMatchabilityOptions options;
  options.neighbours = 0;
  EXPECT_NE(testing::error_of([&] { options.check(); }).find("neighbours must be >= 1"), std::string::npos);
  options.neighbours = 3;
  options.threads = 0;
  EXPECT_NE(testing::error_of([&] { options.check(); }).find("threads must be >= 1"), std::string::npos);
}

}  // namespace
}  // namespace obscura
