#include "obscura/retrieval/imported_retrieval.h"

#include <algorithm>

#include "obscura/features/hloc_h5.h"
#include "obscura/util/error.h"

namespace obscura {

ImportedRetrieval::ImportedRetrieval(const std::filesystem::path& file)
    : file_(file), descriptors_(read_hloc_global_descriptors(file)) {
  for (auto& [name, descriptor] : descriptors_) {
    const float norm = descriptor.norm();
    if (!(norm > 0)) fail("{}:/{}/global_descriptor: all zero", file.string(), name);
    descriptor /= norm;
  }
}

std::vector<std::string> ImportedRetrieval::shortlist(const std::string& query,
                                                      const std::vector<std::string>& references, int count) const {
  const auto it = descriptors_.find(query);
  if (it == descriptors_.end()) fail("{}: no global descriptor for query {}", file_.string(), query);
  std::vector<std::pair<float, std::string>> scored;
  for (const std::string& reference : references) {
    const auto found = descriptors_.find(reference);
    if (reference != query && found != descriptors_.end()) scored.emplace_back(it->second.dot(found->second), reference);
  }
  // Ties in the order of `references`, so the shortlist is deterministic.
  std::stable_sort(scored.begin(), scored.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<std::string> names;
  for (size_t i = 0; i < scored.size() && static_cast<int>(i) < count; ++i) names.push_back(scored[i].second);
  return names;
}

}  // namespace obscura
