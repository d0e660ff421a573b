#include "obscura/map/loaded_map.h"

#include "obscura/features/feature_cache.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/retrieval/global_descriptors.h"
#include "obscura/util/error.h"

namespace obscura {

LoadedMap::LoadedMap(const std::filesystem::path& map_path, const std::filesystem::path& models_dir) {
  MapDatabase map = MapDatabase::open(map_path);
  metadata = map.read_metadata();
  if (metadata.state != MapState::kComplete) {
    fail("{} is an unfinished map (state '{}'); run `obscura map build` again to finish it", map_path.string(),
         map_state_name(metadata.state));
  }
  scheme = recorded_scheme(ObfuscationScheme::from_json(metadata.obfuscation));

  const FeatureConfig features = FeatureConfig::from_json(metadata.features);
  const bool imported = features.imported_file().has_value();
  if (!imported) {
    extractor = make_extractor(features.extractor, features.params, models_dir);
    feature_signature = extractor->signature();
  }
  matcher = MatcherOptions::for_extractor(features.extractor);
  references.reserve(static_cast<size_t>(map.count_references()));  // no copies of decoded features on growth
  map.for_each_reference(/*with_images=*/false, [&](MapReference& stored) {
    const std::string context = map_path.string() + ": reference " + stored.name;
    // Imported features are checked against the first reference's signature: the map
    // needs no access to the file they came from.
    if (feature_signature.empty()) feature_signature = features_signature(stored.features, context);
    LoadedReference reference;
    reference.name = stored.name;
    reference.camera = stored.camera;
    reference.cam_from_world = stored.cam_from_world;
    reference.features = deserialize_features(stored.features, context, feature_signature);
    reference.labels = std::move(stored.labels);
    index_of[reference.name] = static_cast<int>(references.size());
    references.push_back(std::move(reference));
  });
  if (references.empty()) fail("{} holds no reference images", map_path.string());

  retrieval = RetrievalConfig::from_json(metadata.retrieval);
  if (retrieval.method == RetrievalMethod::kVlad) {
    const auto vocabulary_blob = map.get_blob("vlad_vocabulary");
    const auto descriptors = map.get_blob("global_descriptors");
    if (!vocabulary_blob || !descriptors) {
      fail("{}: map has VLAD retrieval but no vocabulary or descriptors", map_path.string());
    }
    vocabulary = deserialize_vlad_vocabulary(*vocabulary_blob, map_path.string());
    retrieval_extractor = make_extractor(retrieval.extractor, retrieval.extractor_params, models_dir);
    index = std::make_unique<RetrievalIndex>(deserialize_global_descriptors(*descriptors, map_path.string()));
  }
}

std::optional<Eigen::VectorXf> LoadedMap::describe(const cv::Mat& image) const {
  if (!vocabulary) return std::nullopt;
  return vlad_encode(*vocabulary, retrieval_extractor->extract(image));
}

}  // namespace obscura
