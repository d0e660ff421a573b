#include "obscura/map/loaded_map.h"

#include <gtest/gtest.h>

#include "obscura/map/map_builder.h"
#include "obscura/testing/scenes.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

// A map whose build stopped before it finished is refused with its state and what to do;
// it is not read as a map with fewer references.
TEST(LoadedMap, RefusesAnUnfinishedMap) {
  const auto path = testing::temp_dir("loaded_map") / "unfinished.obscura";
  {
    MapDatabase map = MapDatabase::create(path);
    MapMetadata metadata;
    metadata.obfuscation = {{"method", "original"}, {"params", nlohmann::json::object()}};
    metadata.features = FeatureConfig{}.to_json();
    metadata.retrieval = RetrievalConfig{}.to_json();
    metadata.state = MapState::kBuilding;
    map.write_metadata(metadata);
  }
  try {
    LoadedMap map(path, {});
    ADD_FAILURE() << "an unfinished map was loaded";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(path.string()), std::string::npos) << message;
    EXPECT_NE(message.find("unfinished map (state 'building')"), std::string::npos) << message;
  }
}

// A map built before a scheme parameter existed records no value for it. Its queries must
// be obfuscated as its references were, so it is read with the value that reproduces that
// (segment's borders on the working grid), not with today's default.
TEST(LoadedMap, AMapRecordedBeforeAParameterExistedKeepsItsObfuscation) {
  OBSCURA_REQUIRE_DATA();
  const auto dir = testing::temp_dir("loaded_map_recorded");
  testing::write_model_subset(testing::fountain_dir() / "sparse", {"0004.jpg", "0005.jpg"}, dir / "model");
  MapBuildOptions options;
  options.images_dir = testing::fountain_dir() / "images";
  options.model_dir = dir / "model";
  options.obfuscation.method = "segment";
  options.features.extractor = "sift";
  options.features.params = Params::parse({"max_size=800", "max_keypoints=500"});
  options.retrieval.params = Params::parse({"clusters=8"});
  build_map(options, dir / "map.obscura");
  EXPECT_EQ(LoadedMap(dir / "map.obscura", {}).scheme.params.values().at("input_borders"), "1");

  {
    MapDatabase map = MapDatabase::open(dir / "map.obscura", /*writable=*/true);
    MapMetadata metadata = map.read_metadata();
    metadata.obfuscation["params"].erase("input_borders");
    map.write_metadata(metadata);
  }
  const LoadedMap old_map(dir / "map.obscura", {});
  EXPECT_EQ(old_map.scheme.params.values().at("input_borders"), "0");
  EXPECT_EQ(old_map.scheme.params.values().at("granularity"), "fine");
}

}  // namespace
}  // namespace obscura
