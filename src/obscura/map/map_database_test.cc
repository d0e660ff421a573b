#include "obscura/map/map_database.h"

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

MapReference example_reference(const std::string& name) {
  MapReference reference;
  reference.name = name;
  reference.camera = Camera(CameraModel::kPinhole, 1536, 1024, {1379.74, 1382.08, 760.595, 503.655});
  reference.cam_from_world = Rigid3d(Eigen::Quaterniond(0.5, -0.5, 0.5, 0.5), Eigen::Vector3d(1, 2, 3));
  reference.image_format = "bilevel-png";
  reference.image = std::string("\x89PNG\0\1", 6);
  reference.features = "features-bytes";
  reference.labels = "labels";
  return reference;
}

TEST(MapDatabase, StoresReferencesAndMetadata) {
  const auto path = testing::temp_dir("map_db") / "map.obscura";
  {
    MapDatabase map = MapDatabase::create(path);
    MapMetadata metadata;
    metadata.obfuscation = {{"method", "segment"}, {"params", {{"render", "borders"}}}};
    metadata.features = {{"name", "sift"}};
    metadata.retrieval = {{"name", "vlad"}};
    metadata.state = MapState::kBuilding;
    metadata.seed = 17;
    metadata.obscura_version = "test";
    metadata.created_at = "2026-12-14T00:00:00Z";
    map.write_metadata(metadata);
    map.put_reference(example_reference("b.jpg"));
    map.put_reference(example_reference("a.jpg"));
    map.put_blob("vocabulary", "vocab");
    map.set_state(MapState::kComplete);
  }
  MapDatabase map = MapDatabase::open(path);
  const MapMetadata metadata = map.read_metadata();
  EXPECT_EQ(metadata.state, MapState::kComplete);
  EXPECT_EQ(metadata.seed, 17u);
  EXPECT_EQ(metadata.obfuscation["params"]["render"], "borders");
  EXPECT_EQ(map.count_references(), 2);
  EXPECT_EQ(map.reference_names(), (std::vector<std::string>{"a.jpg", "b.jpg"}));
  const auto references = map.read_references(false);
  EXPECT_TRUE(references[0].image.empty());
  EXPECT_EQ(references[0].labels, "labels");
  const auto with_image = map.read_reference("b.jpg", true);
  ASSERT_TRUE(with_image.has_value());
  EXPECT_EQ(with_image->image, std::string("\x89PNG\0\1", 6));
  EXPECT_EQ(with_image->camera, example_reference("b.jpg").camera);
  EXPECT_EQ(with_image->cam_from_world.translation, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(*map.get_blob("vocabulary"), "vocab");
  EXPECT_FALSE(map.get_blob("absent").has_value());
  EXPECT_EQ(map.sizes().images, 12);
}

TEST(MapDatabase, StagedDataIsDroppedFromTheFile) {
  const auto path = testing::temp_dir("map_db_staged") / "map.obscura";
  MapDatabase map = MapDatabase::create(path);
  const std::string secret(200000, 's');
  map.put_reference(example_reference("a.jpg"), secret);
  ASSERT_EQ(map.read_staged().size(), 1u);
  map.drop_staged();
  EXPECT_TRUE(map.read_staged().empty());
  EXPECT_LT(std::filesystem::file_size(path), 100000u);
}

// The end of a build is one step: the blobs, the dropped staged data and the complete
// state appear together, so no file is left with neither staged data nor a complete map.
TEST(MapDatabase, CompletingABuildStoresBlobsDropsStagedDataAndMarksItComplete) {
  const auto path = testing::temp_dir("map_db_complete") / "map.obscura";
  MapDatabase map = MapDatabase::create(path);
  MapMetadata metadata;
  metadata.state = MapState::kBuilding;
  map.write_metadata(metadata);
  map.put_reference(example_reference("a.jpg"), std::string(200000, 's'));
  map.complete_build({{"vlad_vocabulary", "vocab"}, {"global_descriptors", "descriptors"}});
  EXPECT_TRUE(map.read_staged().empty());
  EXPECT_EQ(map.read_metadata().state, MapState::kComplete);
  EXPECT_EQ(*map.get_blob("vlad_vocabulary"), "vocab");
  EXPECT_EQ(*map.get_blob("global_descriptors"), "descriptors");
  EXPECT_LT(std::filesystem::file_size(path), 100000u);
}

TEST(MapDatabase, RefusesFilesThatAreNotMaps) {
  const auto dir = testing::temp_dir("map_db_bad");
  write_file_atomic(dir / "text.obscura", "hello, not a database at all, but long enough to look like one maybe");
  EXPECT_THROW(MapDatabase::open(dir / "text.obscura"), Error);
  EXPECT_THROW(MapDatabase::open(dir / "absent.obscura"), Error);
  {
    SqliteDatabase other(dir / "other.sqlite", SqliteDatabase::Mode::kCreate);
    other.execute("CREATE TABLE x (y INT)");
  }
  try {
    MapDatabase::open(dir / "other.sqlite");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not an Obscura map"), std::string::npos);
  }
  MapDatabase::create(dir / "new.obscura");
  EXPECT_THROW(MapDatabase::create(dir / "new.obscura"), Error);
}

}  // namespace
}  // namespace obscura
