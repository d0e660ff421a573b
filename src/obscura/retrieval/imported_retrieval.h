#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace obscura {

// Retrieval by global descriptors another tool computed (hloc's NetVLAD / EigenPlaces /
// DINOv2 output, one file holding the queries' and the references' descriptors): what
// `--retrieval hloc:FILE` selects instead of the map's VLAD. Similarity is the dot
// product of the L2-normalised descriptors, as hloc's pairs_from_retrieval uses.
class ImportedRetrieval {
 public:
  explicit ImportedRetrieval(const std::filesystem::path& file);

  // The `count` references most similar to `query`, best first; references without a
  // descriptor in the file are skipped. Fails naming the file when the query has none.
  std::vector<std::string> shortlist(const std::string& query, const std::vector<std::string>& references,
                                     int count) const;

 private:
  std::filesystem::path file_;
  std::map<std::string, Eigen::VectorXf> descriptors_;  // normalised
};

}  // namespace obscura
