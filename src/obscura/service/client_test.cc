#include "obscura/service/client.h"

#include <memory>
#include <optional>
#include <string>

#include <gtest/gtest.h>

#include "obscura/features/extractor.h"
#include "obscura/localization/localizer.h"
#include "obscura/map/map_database.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/retrieval/vlad.h"
#include "obscura/testing/small_maps.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

TEST(MapInfo, FromJsonNamesWhatIsMissing) {
  RetrievalConfig no_retrieval;
  no_retrieval.method = RetrievalMethod::kNone;
  const nlohmann::json good = {{"scheme", {{"method", "canny"}, {"params", nlohmann::json::object()}}},
                               {"query_form", "two-valued"},
                               {"references", 5},
                               {"retrieval", no_retrieval.to_json()},
                               {"client_computes_descriptor", false}};
  const MapInfo info = MapInfo::from_json(good);
  EXPECT_EQ(info.scheme.method, "canny");
  EXPECT_FALSE(info.scheme.params.values().empty()) << "the scheme comes back resolved";
  EXPECT_EQ(info.references, 5);
  EXPECT_EQ(info.retrieval.method, RetrievalMethod::kNone);
  nlohmann::json missing = good;
  missing.erase("query_form");
  EXPECT_THROW(MapInfo::from_json(missing), Error);
  EXPECT_THROW(MapInfo::from_json(nlohmann::json::array()), Error);
}

TEST(ServiceClient, RefusesUrlsItCannotUse) {
  EXPECT_THROW(ServiceClient("ftp://example.org", {}), Error);
  ClientOptions options;
  options.timeout_s = 0;
  EXPECT_THROW(ServiceClient("http://127.0.0.1:1", options), Error);
  // Nothing listens on port 1: no answer is an error, not a reply.
  ServiceClient client("http://127.0.0.1:1", {});
  EXPECT_THROW(client.get("/healthz"), Error);
}

// Issue 18, defect 6: a server whose /v1/map advertised "original" got the photo itself.
TEST(QueryEncoder, NeverSendsAnUnobfuscatedPhotoUnlessAllowed) {
  MapInfo info;
  info.scheme = resolve_scheme(ObfuscationScheme::parse("original"));
  info.retrieval.method = RetrievalMethod::kNone;
  try {
    QueryEncoder encoder(info, std::nullopt, testing::shared_models_dir());
    ADD_FAILURE() << "an encoder for the original scheme was made without --allow-original";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("--allow-original"), std::string::npos) << e.what();
  }
  const QueryEncoder allowed(info, std::nullopt, testing::shared_models_dir(), /*allow_original=*/true);
  cv::Mat photo(24, 32, CV_8UC3, cv::Scalar(10, 200, 30));
  EXPECT_FALSE(allowed.encode(photo, "p.png", 0).image.empty());
}

// What a server of the small fountain's canny map advertises, as the client receives it.
struct CannyMapClientSetup {
  const testing::SmallFountain& scene = testing::small_fountain();
  Localizer localizer{scene.map("canny"), {testing::shared_models_dir(), std::nullopt}};
  std::optional<std::string> vocabulary_blob = MapDatabase::open(scene.map("canny")).get_blob("vlad_vocabulary");
  MapInfo info;

  CannyMapClientSetup() {
    info.scheme = localizer.query_scheme();
    info.retrieval = RetrievalConfig::from_json(localizer.metadata().retrieval);
    info.client_computes_descriptor = true;
  }
  cv::Mat photo() const { return read_image(scene.image(scene.queries[0])); }
  std::unique_ptr<FeatureExtractor> retrieval_extractor() const {
    return make_extractor(info.retrieval.extractor, info.retrieval.extractor_params, testing::shared_models_dir());
  }
};

// The client encodes a photo exactly as the localizer does for `obscura localize`, so
// the server sees the same image and descriptor.
TEST(QueryEncoder, MatchesTheLocalizersOwnQueryPreparation) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  const CannyMapClientSetup setup;
  EXPECT_THROW(QueryEncoder(setup.info, std::nullopt, testing::shared_models_dir()), Error);
  ASSERT_TRUE(setup.vocabulary_blob.has_value());
  const QueryEncoder encoder(setup.info, setup.vocabulary_blob, testing::shared_models_dir());
  const std::string name = setup.scene.queries[0];
  const cv::Mat photo = setup.photo();
  const EncodedQuery query = encoder.encode(photo, name, 0);
  EXPECT_EQ(query.format, ImageFormat::bilevel_png);
  const cv::Mat sent = decode_image(query.image);
  const cv::Mat expected = setup.localizer.obfuscate_query(photo, name, 0);
  ASSERT_EQ(sent.size(), expected.size());
  EXPECT_EQ(cv::countNonZero(sent != expected), 0);
  ASSERT_TRUE(query.global_descriptor.has_value());
  EXPECT_EQ(*query.global_descriptor, *setup.localizer.global_descriptor(photo));
  EXPECT_LT(query.image.size(), photo.total() / 4) << "a bilevel PNG is far smaller than the photo";
}

// The original scheme: the localizer describes the photo as it is sent (its matched SIFT
// give the descriptor), so the client describes the sent JPEG too, not the photo.
TEST(QueryEncoder, DescribesTheSentPhotoForTheOriginalScheme) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  CannyMapClientSetup setup;
  setup.info.scheme = resolve_scheme(ObfuscationScheme::parse("original"));
  ASSERT_TRUE(setup.vocabulary_blob.has_value());
  const QueryEncoder encoder(setup.info, setup.vocabulary_blob, testing::shared_models_dir(), /*allow_original=*/true);
  const cv::Mat photo = setup.photo();
  const EncodedQuery query = encoder.encode(photo, setup.scene.queries[0], 0);
  EXPECT_EQ(query.format, ImageFormat::jpg);
  const VladVocabulary vocabulary = deserialize_vlad_vocabulary(*setup.vocabulary_blob, "test");
  const auto root_sift = setup.retrieval_extractor();
  ASSERT_TRUE(query.global_descriptor.has_value());
  EXPECT_EQ(*query.global_descriptor, vlad_encode(vocabulary, root_sift->extract(decode_image(query.image))));
  EXPECT_NE(*query.global_descriptor, vlad_encode(vocabulary, root_sift->extract(photo)));
}

// A map whose retrieval features have their own settings (a downscaled photo): the client
// describes the photo with those settings, as the map's references were described.
TEST(QueryEncoder, DescribesThePhotoWithTheMapsRetrievalFeatureSettings) {
  OBSCURA_REQUIRE_DATA();
  OBSCURA_REQUIRE_MODELS();
  CannyMapClientSetup setup;
  setup.info.retrieval.extractor_params.set("max_size", "160");
  ASSERT_TRUE(setup.vocabulary_blob.has_value());
  const QueryEncoder encoder(setup.info, setup.vocabulary_blob, testing::shared_models_dir());
  const cv::Mat photo = setup.photo();
  const EncodedQuery query = encoder.encode(photo, setup.scene.queries[0], 0);
  ASSERT_TRUE(query.global_descriptor.has_value());
  const VladVocabulary vocabulary = deserialize_vlad_vocabulary(*setup.vocabulary_blob, "test");
  EXPECT_EQ(*query.global_descriptor, vlad_encode(vocabulary, setup.retrieval_extractor()->extract(photo)));
  EXPECT_NE(*query.global_descriptor, *setup.localizer.global_descriptor(photo));
}

}  // namespace
}  // namespace obscura
