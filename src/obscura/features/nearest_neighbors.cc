#include "obscura/features/nearest_neighbors.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

#include <Eigen/Core>
#include <opencv2/core/eigen.hpp>
#include <opencv2/flann.hpp>

#include "obscura/features/byte_dot_products.h"
#include "obscura/features/distance_rows.h"
#include "obscura/features/dot_products.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

constexpr int kBlock = 48;  // query rows per distance block: 48 x 8192 floats stay in a 2 MB L2

void offer(TwoNearest& entry, int index, float distance) {
  if (entry.best < 0 || distance < entry.best_distance) {
    entry.second = entry.best;
    entry.second_distance = entry.best_distance;
    entry.best = index;
    entry.best_distance = distance;
  } else if (entry.second < 0 || distance < entry.second_distance) {
    entry.second = index;
    entry.second_distance = distance;
  }
}

// Scans a block of distances (rows: queries from `row0`, columns: database) into the
// forward and backward results. Strict comparisons keep the lowest index on ties.
template <typename T>
void scan_block(const T* distances, int rows, int cols, size_t stride, int row0,
                NeighborSearchResult& result, bool backward) {
  for (int r = 0; r < rows; ++r) {
    const T* row = distances + r * stride;
    TwoNearest& entry = result.forward[row0 + r];
    for (int c = 0; c < cols; ++c) {
      const float d = static_cast<float>(row[c]);
      if (entry.second < 0 || d < entry.second_distance) offer(entry, c, d);
      if (backward) {
        TwoNearest& back = result.backward[c];
        if (back.second < 0 || d < back.second_distance) offer(back, row0 + r, d);
      }
    }
  }
}


// Squared distances rank the same as distances: roots of the two survivors only. A missing
// neighbour keeps index -1 and distance 0.
TwoNearest to_two_nearest(float best_distance, int best, float second_distance, int second) {
  TwoNearest entry;
  entry.best = best;
  entry.second = second;
  entry.best_distance = best >= 0 ? std::sqrt(best_distance) : 0.0f;
  entry.second_distance = second >= 0 ? std::sqrt(second_distance) : 0.0f;
  return entry;
}

// Squared row norms as floats: exact for whole-number descriptors, so byte rows give the
// values their float copies would.
Eigen::VectorXf squared_norms(const cv::Mat& rows) {
  using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  if (rows.type() == CV_32F) return Eigen::Map<const RowMatrix>(rows.ptr<float>(), rows.rows, rows.cols).rowwise().squaredNorm();
  Eigen::VectorXf norms(rows.rows);
  for (int r = 0; r < rows.rows; ++r) {
    const uint8_t* row = rows.ptr<uint8_t>(r);
    int32_t sum = 0;
    for (int k = 0; k < rows.cols; ++k) sum += static_cast<int32_t>(row[k]) * row[k];
    norms[r] = static_cast<float>(sum);
  }
  return norms;
}

// Euclidean brute force over blocks of dot products; `dot_block(row0, rows, out)` writes
// the dot products of query rows row0.. with every database row, one output row each.
template <typename DotBlock>
NeighborSearchResult brute_force_euclidean(const cv::Mat& queries, const cv::Mat& database, bool backward,
                                           bool vectorized_scan, const DotBlock& dot_block) {
  const Eigen::VectorXf query_norms = squared_norms(queries);
  const Eigen::VectorXf database_norms = squared_norms(database);
  const int columns = database.rows;
  std::vector<float> best_distance(columns, std::numeric_limits<float>::infinity()), second_distance = best_distance;
  std::vector<int> best(columns, -1), second(columns, -1);
  const ColumnNearest column_nearest{best_distance.data(), best.data(), second_distance.data(), second.data()};

  NeighborSearchResult result;
  result.forward.resize(queries.rows);
  std::vector<float> block(static_cast<size_t>(std::min(kBlock, queries.rows)) * columns);
  for (int row0 = 0; row0 < queries.rows; row0 += kBlock) {
    const int rows = std::min(kBlock, queries.rows - row0);
    dot_block(row0, rows, block.data());
    for (int r = 0; r < rows; ++r) {
      float* values = block.data() + static_cast<size_t>(r) * columns;
      const RowNearest nearest = scan_distance_row(values, columns, query_norms[row0 + r], database_norms.data(),
                                                   row0 + r, backward ? &column_nearest : nullptr, vectorized_scan);
      result.forward[row0 + r] =
          to_two_nearest(nearest.best_distance, nearest.best, nearest.second_distance, nearest.second);
    }
  }
  if (backward) {
    result.backward.resize(columns);
    for (int c = 0; c < columns; ++c) {
      result.backward[c] = to_two_nearest(best_distance[c], best[c], second_distance[c], second[c]);
    }
  }
  return result;
}

NeighborSearchResult brute_force_float(const cv::Mat& queries, const cv::Mat& database, bool backward,
                                       bool vectorized_scan) {
  const PackedDescriptors packed(database.ptr<float>(), database.rows, database.cols);
  const size_t stride = static_cast<size_t>(database.rows);
  return brute_force_euclidean(queries, database, backward, vectorized_scan, [&](int row0, int rows, float* out) {
    dot_products(queries.ptr<float>(row0), rows, packed, out, stride);
  });
}

// Byte descriptors (SIFT) take the integer kernels: the same dot products, hence the same
// distances and neighbours, as their float copies would give.
NeighborSearchResult brute_force_bytes(const cv::Mat& queries, const cv::Mat& database, bool backward,
                                       ByteKernel kernel, bool vectorized_scan) {
  const PackedByteDescriptors packed(database.ptr<uint8_t>(), database.rows, database.cols, kernel);
  const size_t stride = static_cast<size_t>(database.rows);
  return brute_force_euclidean(queries, database, backward, vectorized_scan, [&](int row0, int rows, float* out) {
    byte_dot_products(queries.ptr<uint8_t>(row0), rows, packed, out, stride);
  });
}

// Binary descriptors as rows of 64-bit words (zero-padded), so that a Hamming distance
// is a few XOR + popcount instructions.
std::vector<uint64_t> pack_bits(const cv::Mat& descriptors, int words) {
  std::vector<uint64_t> packed(static_cast<size_t>(descriptors.rows) * words, 0);
  for (int r = 0; r < descriptors.rows; ++r) {
    std::memcpy(&packed[static_cast<size_t>(r) * words], descriptors.ptr(r), descriptors.cols);
  }
  return packed;
}

template <int kWords>
[[gnu::always_inline]] inline void hamming_rows(const uint64_t* queries, int rows,
                                                const uint64_t* database, int cols, int words,
                                                int* out) {
  const int n = kWords > 0 ? kWords : words;
  for (int r = 0; r < rows; ++r) {
    const uint64_t* q = queries + static_cast<size_t>(r) * n;
    int* row = out + static_cast<size_t>(r) * cols;
    for (int c = 0; c < cols; ++c) {
      const uint64_t* d = database + static_cast<size_t>(c) * n;
      int distance = 0;
      for (int w = 0; w < n; ++w) distance += __builtin_popcountll(q[w] ^ d[w]);
      row[c] = distance;
    }
  }
}

// ORB's 32-byte descriptors get an unrolled kernel; the popcnt build is chosen at run
// time so that the library needs no -march flag.
[[gnu::target("popcnt")]] void hamming_block_popcnt(const uint64_t* q, int rows, const uint64_t* db,
                                                    int cols, int words, int* out) {
  if (words == 4) hamming_rows<4>(q, rows, db, cols, words, out);
  else hamming_rows<0>(q, rows, db, cols, words, out);
}

void hamming_block_portable(const uint64_t* q, int rows, const uint64_t* db, int cols, int words,
                            int* out) {
  if (words == 4) hamming_rows<4>(q, rows, db, cols, words, out);
  else hamming_rows<0>(q, rows, db, cols, words, out);
}

NeighborSearchResult brute_force_binary(const cv::Mat& queries, const cv::Mat& database,
                                        bool backward) {
  NeighborSearchResult result;
  result.forward.resize(queries.rows);
  if (backward) result.backward.resize(database.rows);
  const int words = (queries.cols + 7) / 8;
  const std::vector<uint64_t> q = pack_bits(queries, words);
  const std::vector<uint64_t> db = pack_bits(database, words);
  static const bool has_popcnt = __builtin_cpu_supports("popcnt");
  std::vector<int> distances(static_cast<size_t>(kBlock) * database.rows);
  for (int row0 = 0; row0 < queries.rows; row0 += kBlock) {
    const int rows = std::min(kBlock, queries.rows - row0);
    const uint64_t* block = q.data() + static_cast<size_t>(row0) * words;
    if (has_popcnt) {
      hamming_block_popcnt(block, rows, db.data(), database.rows, words, distances.data());
    } else {
      hamming_block_portable(block, rows, db.data(), database.rows, words, distances.data());
    }
    scan_block(distances.data(), rows, database.rows, database.rows, row0, result, backward);
  }
  return result;
}

// FLANN's randomised structures draw from OpenCV's per-thread generator: seeding it
// for the construction (and restoring it afterwards) makes the index reproducible.
std::unique_ptr<cv::flann::Index> build_flann(const cv::Mat& data, bool hamming, const NeighborSearchOptions& options) {
  const cv::RNG saved = cv::theRNG();
  cv::theRNG() = cv::RNG(options.seed ^ 0x9e3779b97f4a7c15ULL);
  std::unique_ptr<cv::flann::Index> index;
  if (!hamming) {
    index = std::make_unique<cv::flann::Index>(data, cv::flann::KDTreeIndexParams(options.flann_trees),
                                               cvflann::FLANN_DIST_L2);
  } else {
    index = std::make_unique<cv::flann::Index>(data, cv::flann::LshIndexParams(12, 20, 2),
                                               cvflann::FLANN_DIST_HAMMING);
  }
  cv::theRNG() = saved;
  return index;
}

std::vector<TwoNearest> flann_search(const cv::flann::Index& index, const cv::Mat& queries, bool hamming,
                                     int database_size, int k, const NeighborSearchOptions& options) {
  std::vector<TwoNearest> result(queries.rows);
  if (queries.rows == 0 || database_size == 0) return result;
  k = std::min(k, database_size);
  cv::Mat indices, distances;
  // const_cast: cv::flann::Index::knnSearch is not const, but searching leaves the index
  // unchanged; every caller owns its index.
  const_cast<cv::flann::Index&>(index).knnSearch(queries, indices, distances, k,
                                                 cv::flann::SearchParams(options.flann_checks));
  for (int r = 0; r < queries.rows; ++r) {
    for (int j = 0; j < k; ++j) {
      const int i = indices.at<int>(r, j);
      if (i < 0 || i >= database_size) continue;
      const float d = hamming ? static_cast<float>(distances.at<int>(r, j))
                             : std::sqrt(std::max(0.0f, distances.at<float>(r, j)));
      offer(result[r], i, d);
    }
  }
  return result;
}

}  // namespace

void NeighborSearchOptions::check() const {
  if (flann_checks < 1) fail("flann_checks must be >= 1, got {}", flann_checks);
  if (flann_trees < 1 || flann_trees > 64) fail("flann_trees must be in 1..64, got {}", flann_trees);
}

NeighborSearchResult search_neighbors(const cv::Mat& queries, const cv::Mat& database, DescriptorKind kind,
                                      bool backward, const NeighborSearchOptions& options) {
  options.check();
  const int type = descriptor_cv_type(kind);
  if (queries.type() != type || database.type() != type) {
    fail("{} descriptors to match must both be {} (got OpenCV types {} and {})", descriptor_kind_name(kind),
         type == CV_32F ? "CV_32F" : "CV_8U", queries.type(), database.type());
  }
  if (queries.cols != database.cols && !queries.empty() && !database.empty()) {
    fail("descriptors to match have different lengths: {} and {}", queries.cols, database.cols);
  }
  cv::Mat q = queries.isContinuous() ? queries : queries.clone();
  cv::Mat db = database.isContinuous() ? database : database.clone();

  if (q.empty() || db.empty()) {
    NeighborSearchResult result;
    result.forward.resize(q.rows);
    if (backward) result.backward.resize(db.rows);
    return result;
  }
  if (options.method == NeighborSearch::kBruteForce) {
    switch (kind) {
      case DescriptorKind::kFloat: return brute_force_float(q, db, backward, options.vectorized_scan);
      case DescriptorKind::kUint8: return brute_force_bytes(q, db, backward, options.byte_kernel, options.vectorized_scan);
      case DescriptorKind::kBinary: return brute_force_binary(q, db, backward);
    }
  }
  const bool hamming = kind == DescriptorKind::kBinary;
  if (kind == DescriptorKind::kUint8) {  // FLANN's kd-trees take floats
    q.convertTo(q, CV_32F);
    db.convertTo(db, CV_32F);
  }
  NeighborSearchResult result;
  {
    const auto index = build_flann(db, hamming, options);
    result.forward = flann_search(*index, q, hamming, db.rows, 2, options);
  }
  if (backward) {
    const auto index = build_flann(q, hamming, options);
    result.backward = flann_search(*index, db, hamming, q.rows, 1, options);
  }
  return result;
}

}  // namespace obscura
