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

TEST(MapConfig, RetrievalExtractorSettingsAreStoredAndOldMapsReadAsTheExtractorDefaults) {
  RetrievalConfig config;
  config.extractor_params.set("max_size", "640");
  const RetrievalConfig back = RetrievalConfig::from_json(config.to_json());
  EXPECT_EQ(back.extractor_params.get_int("max_size", 0), 640);

  // New maps of private schemes describe photos at 640 px; of originals, as the SIFT matched.
  EXPECT_EQ(retrieval_extractor_defaults("segment").get_int("max_size", 0), 640);
  EXPECT_TRUE(retrieval_extractor_defaults("original").values().empty());

  nlohmann::json old_map = RetrievalConfig{}.to_json();
  old_map.erase("extractor_params");
  EXPECT_TRUE(RetrievalConfig::from_json(old_map).extractor_params.values().empty());
  // An older map (RootSIFT's defaults: full size) is reused by eval and resumed by map
  // build with those defaults, left out or spelled out, and not with another size.
  EXPECT_TRUE(same_retrieval_settings(old_map, RetrievalConfig{}));
  EXPECT_FALSE(same_retrieval_settings(old_map, config));
  RetrievalConfig full_size;
  full_size.extractor_params.set("max_size", "1600");
  EXPECT_TRUE(same_retrieval_settings(old_map, full_size));
  nlohmann::json empty_params = RetrievalConfig{}.to_json();
  empty_params["extractor_params"] = nlohmann::json::object();
  EXPECT_TRUE(same_retrieval_settings(empty_params, full_size));

  nlohmann::json bad = config.to_json();
  bad["extractor_params"] = "max_size=640";
  EXPECT_THROW(RetrievalConfig::from_json(bad), Error);
}

}  // namespace
}  // namespace obscura
