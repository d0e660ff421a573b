#pragma once

#include <string>
#include <vector>

#include "obscura/features/features.h"
#include "obscura/features/nearest_neighbors.h"
#include "obscura/util/params.h"

namespace obscura {

// How to search (brute force, FLANN, or brute force up to a size) and which nearest
// neighbours to keep. Every kept match carries a confidence:
//   with the ratio test:         1 − d1/d2 (Lowe's distinctiveness, in [0, 1]);
//   float / uint8, no ratio test: the cosine similarity of the two descriptors;
//   binary, without ratio test:  1 − Hamming distance / bits.
struct MatcherOptions {
  double ratio = 0.8;       // keep when d1 < ratio · d2 (Lowe); >= 1 turns the test off
  bool mutual = true;       // keep only mutual nearest neighbours
  double min_cosine = -1;   // float / uint8 descriptors: keep when cosine similarity >= this; -1: off
  int max_hamming = 0;      // binary descriptors: keep when Hamming distance <= this; 0: off
  int top_n = 0;            // keep the N most confident (paper: 1024); 0: all

  // "brute" (exact), "flann" (approximate), "auto": FLANN once both sides have at least
  // flann_min_size descriptors. Brute force grows quadratically, FLANN (two indices for
  // the mutual check, 128 checks) about linearly; measured on 2 cores they break even
  // near 20000 random 128-D descriptors per side (3.4 s vs 4.0 s) and brute force wins
  // clearly below (SIFT, 4500 per side: 0.2 s vs 0.66 s).
  std::string search = "auto";
  int flann_min_size = 30000;
  NeighborSearchOptions neighbor;  // FLANN settings and seed

  // The settings that suit an extractor's descriptors: SIFT-like and binary ones get
  // mutual NN + ratio 0.8; XFeat gets its own matcher's mutual NN + cosine >= 0.82, plus
  // a ratio test at 0.9, which on Strecha raises the share of correct matches from
  // about 75 % to about 82 % for a fifth fewer matches.
  static MatcherOptions for_extractor(const std::string& extractor);
  // Reads ratio, mutual, min_cosine, max_hamming, top_n, search, flann_min_size,
  // flann_checks, flann_trees, seed from `params` over `defaults`.
  static MatcherOptions from_params(const Params& params, const MatcherOptions& defaults);
  void check() const;
};

// Matches `query` to `reference` (same extractor and descriptor type). Matches come back
// most confident first; each query and (with `mutual`) each reference keypoint is used
// at most once.
std::vector<Match> match_features(const Features& query, const Features& reference,
                                  const MatcherOptions& options);

}  // namespace obscura
