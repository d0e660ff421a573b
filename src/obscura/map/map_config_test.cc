#include "obscura/map/map_config.h"

#include <gtest/gtest.h>

#include "obscura/util/error.h"

namespace obscura {
namespace {

TEST(MapConfig, RetrievalSettingsRoundTripThroughTheirNames) {
  RetrievalConfig config;
  config.method = RetrievalMethod::kNone;
  config.source = RetrievalSource::kObfuscated;
  const nlohmann::json json = config.to_json();
  EXPECT_EQ(json["method"], "none");
  EXPECT_EQ(json["source"], "obfuscated");
  const RetrievalConfig back = RetrievalConfig::from_json(json);
  EXPECT_EQ(back.method, RetrievalMethod::kNone);
  EXPECT_EQ(back.source, RetrievalSource::kObfuscated);
  nlohmann::json bad = json;
  bad["method"] = "netvlad";
  EXPECT_THROW(RetrievalConfig::from_json(bad), Error);
  EXPECT_THROW(parse_retrieval_source("canny"), Error);
}

}  // namespace
}  // namespace obscura
