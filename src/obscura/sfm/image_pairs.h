#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "obscura/features/features.h"

namespace obscura {

// Which image pairs structure from motion matches when Obscura's matcher does the
// matching (brute-force descriptor matching costs about as much per pair as COLMAP's).
struct ImagePairOptions {
  int exhaustive_max_images = 30;  // every pair up to this many images
  int neighbors = 20;              // above: each image with its most similar others
  uint64_t seed = 0;               // for the VLAD vocabulary of the shortlist
  void check() const;
};

// Every pair (i, j), i < j, of `count` images.
std::vector<std::pair<int, int>> all_image_pairs(int count);

// Each image paired with its `neighbors` most similar others by the cosine similarity of
// VLAD vectors (a vocabulary trained on `features`, float descriptors such as RootSIFT),
// as (i, j) with i < j, each pair once, sorted.
std::vector<std::pair<int, int>> retrieval_image_pairs(const std::vector<Features>& features, int neighbors,
                                                       uint64_t seed);

}  // namespace obscura
