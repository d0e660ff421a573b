#include "obscura/map/map_builder.h"

#include <gtest/gtest.h>

#include "obscura/io/image_codec.h"
#include "obscura/map/map_database.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/retrieval/global_descriptors.h"
#include "obscura/testing/scenes.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;

MapBuildOptions small_map_options(const fs::path& model, const std::string& method) {
  MapBuildOptions options;
  options.images_dir = testing::fountain_dir() / "images";
  options.model_dir = model;
  options.obfuscation.method = method;
  options.features.extractor = "sift";
  options.features.params = Params::parse({"max_size=800", "max_keypoints=1500"});
  options.retrieval.params = Params::parse({"clusters=16"});
  options.models_dir = testing::shared_models_dir();
  options.seed = 5;
  return options;
}

TEST(MapBuilder, StoresObfuscatedReferencesNeverOriginals) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  const fs::path dir = testing::temp_dir("map_builder_canny");
  testing::write_model_subset(testing::fountain_dir() / "sparse", {"0003.jpg", "0004.jpg", "0005.jpg"}, dir / "model");
  const MapBuildSummary summary = build_map(small_map_options(dir / "model", "canny"), dir / "map.obscura");
  EXPECT_TRUE(summary.complete);
  EXPECT_EQ(summary.references, 3);
  EXPECT_EQ(summary.added_with_hidden, 0);
  EXPECT_FALSE(fs::exists(dir / "map.obscura.partial"));

  MapDatabase map = MapDatabase::open(dir / "map.obscura");
  EXPECT_EQ(map.read_metadata().state, MapState::kComplete);
  EXPECT_EQ(map.read_metadata().obfuscation["method"], "canny");
  EXPECT_TRUE(map.read_staged().empty());  // the original images' retrieval features are gone
  for (const MapReference& reference : map.read_references(/*with_images=*/true)) {
    EXPECT_EQ(reference.image_format, "bilevel-png");
    const cv::Mat stored = decode_image(reference.image);
    EXPECT_TRUE(is_two_valued(stored)) << reference.name;
    EXPECT_EQ(stored.size(), cv::Size(1536, 1024));
    EXPECT_FALSE(reference.features.empty());
  }
  const GlobalDescriptorSet descriptors = deserialize_global_descriptors(*map.get_blob("global_descriptors"), "test");
  EXPECT_EQ(descriptors.size(), 3u);
  EXPECT_EQ(descriptors.source, "original");
}

// The text filter's regions are counted as the obfuscator reports them. On fountain the
// detector takes the basin's carved panel for text in every view (docs/accuracy.md).
TEST(MapBuilder, TheSummarySaysHowMuchTheTextFilterHid) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  const fs::path dir = testing::temp_dir("map_builder_text_filter");
  const std::vector<std::string> names = {"0004.jpg", "0005.jpg"};
  testing::write_model_subset(testing::fountain_dir() / "sparse", names, dir / "model");
  MapBuildOptions options = small_map_options(dir / "model", "segment");
  options.obfuscation = ObfuscationScheme::parse("segment(text-filter=1)");
  const MapBuildSummary summary = build_map(options, dir / "map.obscura");
  const auto obfuscator = make_obfuscator(options.obfuscation, testing::shared_models_dir());
  int with_hidden = 0;
  double share = 0;
  for (const std::string& name : names) {
    const cv::Mat mask =
        obfuscator->apply(read_image(testing::fountain_dir() / "images" / name), {testing::shared_models_dir(), 5, name})
            .mask;
    const double hidden = mask.empty() ? 0.0 : cv::countNonZero(mask) / static_cast<double>(mask.total());
    with_hidden += hidden > 0;
    share += hidden / names.size();
  }
  EXPECT_EQ(summary.added_with_hidden, with_hidden);
  EXPECT_NEAR(summary.added_mean_hidden_share, share, 1e-12);
  EXPECT_EQ(summary.added_with_hidden, 2);
  EXPECT_LT(summary.added_mean_hidden_share, 0.1);
}

TEST(MapBuilder, ShardsMergeIntoTheSameMapAndInterruptedBuildsResume) {
  OBSCURA_REQUIRE_DATA();
  const fs::path dir = testing::temp_dir("map_builder_shards");
  testing::write_model_subset(testing::fountain_dir() / "sparse", {"0002.jpg", "0003.jpg", "0004.jpg"}, dir / "model");
  MapBuildOptions options = small_map_options(dir / "model", "original");
  options.features.params = Params::parse({"max_size=400", "max_keypoints=300"});
  build_map(options, dir / "whole.obscura");

  std::vector<fs::path> shards;
  for (int i = 0; i < 2; ++i) {
    MapBuildOptions shard = options;
    shard.shard = Shard{i, 2};
    const MapBuildSummary summary = build_map(shard, dir / "sharded.obscura");
    EXPECT_FALSE(summary.complete);
    shards.push_back(partial_map_path(dir / "sharded.obscura", shard.shard));
  }
  EXPECT_FALSE(fs::exists(dir / "sharded.obscura"));
  merge_map_shards(shards, dir / "sharded.obscura");

  MapDatabase whole = MapDatabase::open(dir / "whole.obscura");
  MapDatabase sharded = MapDatabase::open(dir / "sharded.obscura");
  EXPECT_EQ(whole.reference_names(), sharded.reference_names());
  EXPECT_EQ(*whole.get_blob("global_descriptors"), *sharded.get_blob("global_descriptors"));
  EXPECT_EQ(whole.read_references(false)[1].features, sharded.read_references(false)[1].features);

  // A build interrupted after the first shard's references resumes and keeps them.
  fs::copy_file(shards[0], dir / "resumed.obscura.partial");
  const MapBuildSummary resumed = build_map(options, dir / "resumed.obscura");
  EXPECT_EQ(resumed.resumed, 2);
  EXPECT_EQ(resumed.added, 1);
  EXPECT_EQ(*MapDatabase::open(dir / "resumed.obscura").get_blob("global_descriptors"),
            *whole.get_blob("global_descriptors"));

  // Resuming with other settings is refused rather than mixing two schemes.
  fs::copy_file(shards[1], dir / "other.obscura.partial");
  MapBuildOptions other = options;
  other.obfuscation.method = "blur";
  EXPECT_THROW(build_map(other, dir / "other.obscura"), Error);
}

TEST(MapBuilder, BadInputsNameTheProblem) {
  OBSCURA_REQUIRE_DATA();
  const fs::path dir = testing::temp_dir("map_builder_bad");
  MapBuildOptions options = small_map_options(testing::fountain_dir() / "sparse", "original");
  options.images_dir = dir / "absent";
  EXPECT_THROW(build_map(options, dir / "map.obscura"), Error);
  options = small_map_options(dir / "no_model", "original");
  EXPECT_THROW(build_map(options, dir / "map.obscura"), Error);
  options = small_map_options(testing::fountain_dir() / "sparse", "no-such-method");
  EXPECT_THROW(build_map(options, dir / "map.obscura"), Error);
  options = small_map_options(testing::fountain_dir() / "sparse", "original");
  options.retrieval.params = Params::parse({"clustres=8"});
  EXPECT_THROW(build_map(options, dir / "map.obscura"), Error);
  EXPECT_FALSE(fs::exists(dir / "map.obscura"));
}

}  // namespace
}  // namespace obscura
