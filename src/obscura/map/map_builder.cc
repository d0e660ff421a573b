#include "obscura/map/map_builder.h"

#include <algorithm>
#include <chrono>
#include <ctime>
#include <mutex>
#include <set>

#include "obscura/features/extractor.h"
#include "obscura/features/feature_cache.h"
#include "obscura/features/imported_features.h"
#include "obscura/io/colmap_model.h"
#include "obscura/io/image_codec.h"
#include "obscura/io/label_map_codec.h"
#include "obscura/map/map_database.h"
#include "obscura/obfuscation/batch_obfuscation.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/retrieval/global_descriptors.h"
#include "obscura/retrieval/vlad.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"
#include "obscura/util/output_path.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

std::string utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &utc);
  return text;
}

MapMetadata metadata_for(const MapBuildOptions& options, const ObfuscationScheme& scheme) {
  MapMetadata metadata;
  metadata.obfuscation = scheme.to_json();
  metadata.features = options.features.to_json();
  metadata.retrieval = options.retrieval.to_json();
  metadata.state = MapState::kBuilding;
  metadata.seed = options.seed;
  metadata.obscura_version = OBSCURA_VERSION;
  metadata.created_at = utc_now();
  return metadata;
}

bool same_settings(const MapMetadata& a, const MapMetadata& b) {
  return a.obfuscation == b.obfuscation && a.features == b.features &&
         same_retrieval_settings(a.retrieval, RetrievalConfig::from_json(b.retrieval)) && a.seed == b.seed;
}

ImageFormat storage_format(const std::string& requested, const ObfuscationScheme& scheme, const ObfuscatedImage& image) {
  if (requested != "auto") {
    const ImageFormat format = parse_image_format(requested);
    if ((format == ImageFormat::bilevel_png || format == ImageFormat::pbm_zst) && !image.two_valued) {
      fail("--image-format {}: the {} obfuscation does not give two-valued images", requested, scheme.method);
    }
    return format;
  }
  return auto_image_format(image);
}

// Trains retrieval on the staged local features and stores the vocabulary and the
// references' global descriptors, dropping the staged data in the same transaction. A
// map already complete (killed before its rename) is only vacuumed again.
void finalize(MapDatabase& map, const RetrievalConfig& retrieval, uint64_t seed) {
  if (map.read_metadata().state == MapState::kComplete) {
    map.drop_staged();
    return;
  }
  std::vector<std::pair<std::string, std::string>> blobs;
  if (retrieval.method == RetrievalMethod::kVlad) {
    const auto staged = map.read_staged();
    if (staged.size() != static_cast<size_t>(map.count_references())) {
      fail("{}: {} references but {} staged retrieval feature sets", map.path().string(), map.count_references(),
           staged.size());
    }
    std::vector<Features> features;
    features.reserve(staged.size());
    for (const auto& [name, blob] : staged) features.push_back(deserialize_features(blob, name));
    std::vector<const Features*> pointers;
    for (const Features& f : features) pointers.push_back(&f);
    VladOptions vlad = VladOptions::from_params(retrieval.params);
    if (!retrieval.params.has("seed")) vlad.kmeans.seed = seed;
    const VladVocabulary vocabulary = train_vlad(pointers, vlad);
    GlobalDescriptorSet set;
    set.method = vocabulary.method();
    set.source = retrieval_source_name(retrieval.source);
    set.descriptors.resize(static_cast<Eigen::Index>(features.size()), vocabulary.dimension());
    for (size_t i = 0; i < features.size(); ++i) {
      set.names.push_back(staged[i].first);
      set.descriptors.row(static_cast<Eigen::Index>(i)) = vlad_encode(vocabulary, features[i]).transpose();
    }
    blobs.emplace_back("vlad_vocabulary", serialize_vlad_vocabulary(vocabulary));
    blobs.emplace_back("global_descriptors", serialize_global_descriptors(set));
  }
  map.complete_build(blobs);
}

}  // namespace

void MapBuildOptions::check() const {
  if (jobs < 1) fail("--jobs must be at least 1");
  if (retrieval.method == RetrievalMethod::kVlad) {
    VladOptions::from_params(retrieval.params).check();
    retrieval.params.check_all_used("--retrieval-set");
  }
  if (image_format != "auto") parse_image_format(image_format);
}

fs::path partial_map_path(const fs::path& out, const Shard& shard) {
  if (shard.whole()) return fs::path(out.string() + ".partial");
  return fs::path(fmt::format("{}.shard-{}-of-{}", out.string(), shard.index, shard.count));
}

MapBuildSummary build_map(const MapBuildOptions& options, const fs::path& out, const ProgressCallback& progress) {
  check_output_file(out, "map");
  options.check();
  const ObfuscationScheme scheme = resolve_scheme(options.obfuscation);
  const ColmapModel model = read_colmap_model(options.model_dir);
  if (!fs::is_directory(options.images_dir)) fail("image folder {} does not exist", options.images_dir.string());

  std::vector<const ColmapImage*> images;
  const std::set<std::string> excluded(options.exclude.begin(), options.exclude.end());
  for (const auto& [id, image] : model.images) {
    if (!excluded.count(image.name)) images.push_back(&image);
  }
  std::sort(images.begin(), images.end(), [](const ColmapImage* a, const ColmapImage* b) { return a->name < b->name; });
  std::vector<const ColmapImage*> selected;
  for (size_t i = 0; i < images.size(); ++i) {
    if (options.shard.contains(i)) selected.push_back(images[i]);
  }

  const auto obfuscator = make_obfuscator(scheme, options.models_dir);
  const std::optional<std::filesystem::path> imported_file = options.features.imported_file();
  const std::optional<ImportedFeatures> imported =
      imported_file ? std::optional<ImportedFeatures>(std::in_place, *imported_file) : std::nullopt;
  const auto extractor =
      imported ? nullptr : make_extractor(options.features.extractor, options.features.params, options.models_dir);
  if (imported) {
    for (const ColmapImage* image : selected) {
      if (!imported->has(image->name)) fail("{}: no features for reference image {}", imported_file->string(), image->name);
    }
  }
  const bool train_retrieval = options.retrieval.method == RetrievalMethod::kVlad;
  const auto retrieval_extractor =
      train_retrieval
          ? make_extractor(options.retrieval.extractor, options.retrieval.extractor_params, options.models_dir)
          : nullptr;

  const fs::path partial = partial_map_path(out, options.shard);
  const MapMetadata metadata = metadata_for(options, scheme);
  MapBuildSummary summary;
  std::optional<MapDatabase> map;
  if (fs::exists(partial)) {
    map.emplace(MapDatabase::open(partial, /*writable=*/true));
    if (!same_settings(map->read_metadata(), metadata)) {
      fail("{} is an interrupted build with other settings; delete it or build with the same settings",
           partial.string());
    }
    summary.resumed = static_cast<int>(map->count_references());
  } else {
    map.emplace(MapDatabase::create(partial));
    map->write_metadata(metadata);
  }

  std::vector<const ColmapImage*> todo;
  for (const ColmapImage* image : selected) {
    if (!map->has_reference(image->name)) todo.push_back(image);
  }
  std::vector<ImageFile> inputs;
  for (const ColmapImage* image : todo) inputs.push_back({options.images_dir / image->name, image->name});
  BatchObfuscationOptions batch;
  batch.models_dir = options.models_dir;
  batch.seed = options.seed;
  batch.jobs = options.jobs;
  std::mutex write_mutex;
  const size_t already = selected.size() - todo.size();
  auto store = [&](size_t item, const cv::Mat& original, const ObfuscatedImage& obfuscated) {
    const ColmapImage& image = *todo[item];
    const Camera& camera = model.camera_of(image);
    if (original.cols != camera.width || original.rows != camera.height) {
      fail("{}: image is {}x{} but its camera in {} is {}x{}", inputs[item].path.string(), original.cols,
           original.rows, options.model_dir.string(), camera.width, camera.height);
    }
    const ImageFormat format = storage_format(options.image_format, scheme, obfuscated);

    MapReference reference;
    reference.name = image.name;
    reference.camera = camera;
    reference.cam_from_world = image.cam_from_world;
    reference.image_format = std::string(image_format_name(format));
    reference.image = encode_image(obfuscated.image, format);
    // Features come from what the server stores, so a lossy encoding is accounted for.
    const cv::Mat stored = decode_image(reference.image, {}, image.name);
    reference.features =
        imported ? serialize_features(imported->of(image.name, cv::Size(camera.width, camera.height)), imported->signature())
                 : serialize_features(extractor->extract(stored), extractor->signature());
    if (!obfuscated.labels.empty()) reference.labels = encode_label_map(obfuscated.labels);
    const double hidden = hidden_share(obfuscated);
    std::string staged;
    if (train_retrieval) {
      const cv::Mat& source = options.retrieval.source == RetrievalSource::kOriginal ? original : stored;
      staged = serialize_features(retrieval_extractor->extract(source), retrieval_extractor->signature());
    }
    std::lock_guard lock(write_mutex);
    map->put_reference(reference, staged);
    summary.added_with_hidden += hidden > 0;
    summary.added_mean_hidden_share += hidden;
  };
  obfuscate_batch(*obfuscator, inputs, batch, store, [&](size_t done, size_t) {
    if (progress) progress(already + done, selected.size());
  });
  summary.added = static_cast<int>(todo.size());
  if (summary.added > 0) summary.added_mean_hidden_share /= summary.added;
  summary.references = static_cast<int>(map->count_references());
  if (!options.shard.whole()) return summary;

  if (summary.references == 0) fail("{}: the model has no images, so the map would be empty", options.model_dir.string());
  finalize(*map, options.retrieval, options.seed);
  map.reset();
  commit_atomic(partial, out);
  summary.complete = true;
  return summary;
}

MapBuildSummary merge_map_shards(const std::vector<fs::path>& shards, const fs::path& out) {
  if (shards.empty()) fail("map merge: no shard files given");
  check_output_file(out, "map");
  const fs::path partial = partial_map_path(out, Shard{});
  if (fs::exists(partial)) fs::remove(partial);
  std::optional<MapMetadata> metadata;
  std::optional<MapDatabase> merged;
  MapBuildSummary summary;
  for (const fs::path& shard_path : shards) {
    MapDatabase shard = MapDatabase::open(shard_path);
    const MapMetadata shard_metadata = shard.read_metadata();
    if (!metadata) {
      metadata = shard_metadata;
      merged.emplace(MapDatabase::create(partial));
      MapMetadata building = *metadata;
      building.state = MapState::kBuilding;
      merged->write_metadata(building);
    } else if (!same_settings(*metadata, shard_metadata)) {
      fail("map merge: {} was built with other settings than {}", shard_path.string(), shards.front().string());
    }
    const auto staged = shard.read_staged();
    std::map<std::string, std::string> staged_by_name(staged.begin(), staged.end());
    for (MapReference& reference : shard.read_references(/*with_images=*/true)) {
      if (merged->has_reference(reference.name)) {
        fail("map merge: reference {} is in two shards", reference.name);
      }
      const auto it = staged_by_name.find(reference.name);
      merged->put_reference(reference, it == staged_by_name.end() ? std::string() : it->second);
      ++summary.added;
    }
  }
  summary.references = static_cast<int>(merged->count_references());
  finalize(*merged, RetrievalConfig::from_json(metadata->retrieval), metadata->seed);
  merged.reset();
  commit_atomic(partial, out);
  summary.complete = true;
  return summary;
}

}  // namespace obscura
