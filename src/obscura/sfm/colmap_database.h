#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "obscura/features/features.h"

namespace obscura {

// COLMAP's database (COLMAP 3.8 schema: tables cameras, images, keypoints, descriptors,
// matches, two_view_geometries), as far as importing features and matches computed
// outside COLMAP needs it. Image pairs are keyed by
//   pair_id = min(id1, id2) · 2147483647 + max(id1, id2),
// and a pair's match rows list (keypoint of the smaller id, keypoint of the larger id).
constexpr int64_t kColmapMaxImageId = 2147483647;
int64_t colmap_pair_id(int64_t image_id1, int64_t image_id2);
std::pair<int64_t, int64_t> colmap_image_pair(int64_t pair_id);  // (smaller id, larger id)

// Matches between two images, named as in COLMAP's images table; Match::query indexes
// image1's keypoints, Match::reference image2's.
struct ColmapPairMatches {
  std::string image1, image2;
  std::vector<Match> matches;
};

// Image name -> image_id of an existing COLMAP database.
std::map<std::string, int64_t> read_colmap_image_ids(const std::filesystem::path& database);

// Replaces the keypoints of every image in `keypoints` (x, y in COLMAP's pixel
// convention, written as 2-column float32 rows as hloc does: the mapper uses positions
// only, and COLMAP's scale and orientation conventions differ from Obscura's) and writes
// the raw matches of each pair, in one transaction. The images must already be in the
// database (COLMAP's feature_importer puts them there with their cameras). Geometric
// verification is left to COLMAP (matches_importer), which verifies pairs that have
// matches but no two-view geometry. Throws naming the database and the image or pair
// for an unknown image, a match index outside an image's keypoints, a pair given twice
// or an image paired with itself; nothing is written then.
void write_colmap_keypoints_and_matches(const std::filesystem::path& database,
                                        const std::map<std::string, std::vector<Keypoint>>& keypoints,
                                        const std::vector<ColmapPairMatches>& pairs);

// What a database holds, for reports and tests.
struct ColmapDatabaseSummary {
  int images = 0;
  int cameras = 0;
  int64_t keypoints = 0;       // rows of the keypoints table, summed
  int matched_pairs = 0;       // pairs with at least one raw match
  int64_t matches = 0;         // raw matches, summed
  int verified_pairs = 0;      // two-view geometries with at least one inlier match
  int64_t inlier_matches = 0;  // their inlier matches, summed
};
ColmapDatabaseSummary read_colmap_database_summary(const std::filesystem::path& database);

// The raw matches of pair (image_id1, image_id2) as COLMAP stores them (rows of the
// smaller id first); empty when the pair has none.
std::vector<std::pair<uint32_t, uint32_t>> read_colmap_matches(const std::filesystem::path& database,
                                                               int64_t image_id1, int64_t image_id2);

}  // namespace obscura
