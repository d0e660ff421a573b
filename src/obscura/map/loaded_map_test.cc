#include "obscura/map/loaded_map.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace obscura
