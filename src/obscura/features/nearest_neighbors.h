#pragma once

#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "obscura/features/byte_dot_products.h"
#include "obscura/features/features.h"

namespace obscura {

// The two nearest database descriptors of one query descriptor. Distances are Euclidean
// for float and uint8 descriptors and Hamming (bits) for binary ones; an index is -1 when the
// database has too few entries (or an approximate search found too few).
struct TwoNearest {
  int best = -1;
  int second = -1;
  float best_distance = 0;
  float second_distance = 0;
};

enum class NeighborSearch {
  kBruteForce,  // exact
  kFlann,       // approximate: randomised kd-trees (float), multi-probe LSH (binary)
};

struct NeighborSearchOptions {
  NeighborSearch method = NeighborSearch::kBruteForce;
  int flann_checks = 128;  // leaves visited per kd-tree query
  int flann_trees = 4;
  uint64_t seed = 0;       // FLANN builds its randomised structures from this seed
  // Brute force on byte descriptors: every kernel gives the same neighbours; another than
  // the fastest only to compare them.
  ByteKernel byte_kernel = fastest_byte_kernel();
  // Brute force: the distance rows are scanned in one AVX2 pass where the CPU has it; the
  // portable scan finds the same neighbours, and is chosen here only to compare them.
  bool vectorized_scan = true;

  void check() const;
};

// For every row of `queries`, its two nearest rows of `database` (both of `kind`, the
// same width). With `backward`, also every database row's nearest query row, for
// mutual-nearest-neighbour checks (brute force gets it from the same distance blocks).
struct NeighborSearchResult {
  std::vector<TwoNearest> forward;
  std::vector<TwoNearest> backward;
};
NeighborSearchResult search_neighbors(const cv::Mat& queries, const cv::Mat& database, DescriptorKind kind,
                                      bool backward, const NeighborSearchOptions& options);

}  // namespace obscura
