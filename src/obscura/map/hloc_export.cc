#include "obscura/map/hloc_export.h"

#include <algorithm>
#include <set>

#include "obscura/features/extraction_options.h"
#include "obscura/features/hloc_h5.h"
#include "obscura/features/hloc_pairs.h"
#include "obscura/map/loaded_map.h"
#include "obscura/util/error.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

std::vector<std::string> shortlist(const LoadedMap& map, size_t reference, int count) {
  const std::string& name = map.references[reference].name;
  std::vector<std::string> names;
  if (map.index) {
    const GlobalDescriptorSet& set = map.index->descriptors();
    const auto row = std::find(set.names.begin(), set.names.end(), name) - set.names.begin();
    if (row == static_cast<std::ptrdiff_t>(set.names.size())) fail("map: no global descriptor for reference {}", name);
    const Eigen::VectorXf descriptor = set.descriptors.row(row).transpose();
    for (const RetrievalHit& hit : map.index->search(descriptor, count, set.method, name)) {
      names.push_back(set.names[hit.index]);
    }
    return names;
  }
  for (const LoadedReference& other : map.references) {
    if (static_cast<int>(names.size()) == count) break;
    if (other.name != name) names.push_back(other.name);
  }
  return names;
}

}  // namespace

double hloc_keypoint_uncertainty(const FeatureConfig& config, cv::Size size) {
  if (config.imported_file()) return 1.0;
  const int max_size = ExtractionOptions::from_params(config.params, {}).max_size;
  const int longer = std::max(size.width, size.height);
  return max_size > 0 && longer > max_size ? static_cast<double>(longer) / max_size : 1.0;
}

void write_hloc_export(const fs::path& out_dir, const HlocExport& data) {
  fs::create_directories(out_dir);
  HlocFeatureWriteOptions write;
  write.normalize_descriptors = true;
  write.keypoint_geometry = true;
  write.uncertainty = data.uncertainty;
  write_hloc_features(out_dir / "features.h5", data.features, write);
  write_hloc_pairs(out_dir / "pairs.txt", data.pairs);
  write_hloc_matches(out_dir / "matches.h5", data.matches);
}

void HlocExportOptions::check() const {
  if (pairs_per_reference < 1) fail("pairs_per_reference: expected at least 1, got {}", pairs_per_reference);
}

HlocExportSummary export_map_for_hloc(const fs::path& map_path, const fs::path& out_dir,
                                      const HlocExportOptions& options, const fs::path& models_dir) {
  options.check();
  const LoadedMap map(map_path, models_dir);
  const FeatureConfig config = FeatureConfig::from_json(map.metadata.features);

  HlocExport data;
  for (const LoadedReference& reference : map.references) {
    data.features[reference.name] = reference.features;
    data.uncertainty[reference.name] =
        hloc_keypoint_uncertainty(config, cv::Size(reference.camera.width, reference.camera.height));
  }
  std::set<std::pair<std::string, std::string>> matched;
  MatcherOptions matcher = map.matcher;
  matcher.top_n = 0;
  for (size_t i = 0; i < map.references.size(); ++i) {
    const LoadedReference& reference = map.references[i];
    for (const std::string& other : shortlist(map, i, options.pairs_per_reference)) {
      data.pairs.emplace_back(reference.name, other);
      if (matched.count({other, reference.name}) || !matched.insert({reference.name, other}).second) continue;
      const Features& other_features = map.references[map.index_of.at(other)].features;
      data.matches.push_back({reference.name, other, reference.features.size(),
                              match_features(reference.features, other_features, matcher)});
    }
  }
  write_hloc_export(out_dir, data);
  return {static_cast<int>(data.features.size()), static_cast<int>(data.pairs.size()),
          static_cast<int>(data.matches.size())};
}

}  // namespace obscura
