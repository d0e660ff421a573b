#include "obscura/localization/guided_matching.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include <Eigen/Geometry>
#include <opencv2/core/hal/hal.hpp>

#include "obscura/geometry/skew.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

// Undistorted normalized bearings (x, y, 1); nothing where a pixel cannot be undistorted.
std::vector<std::optional<Eigen::Vector3d>> bearings(const Features& features, const Camera& camera) {
  std::vector<std::optional<Eigen::Vector3d>> result;
  result.reserve(features.size());
  for (const Keypoint& keypoint : features.keypoints) {
    const auto normalized = camera.pixel_to_normalized(keypoint.position());
    result.push_back(normalized ? std::optional<Eigen::Vector3d>(normalized->homogeneous()) : std::nullopt);
  }
  return result;
}

// The reference bearings in strips of neighbouring x, each strip by increasing y, as
// columns (x, y; the third coordinate is 1) with the keypoint of each entry: the keypoints
// near a line then lie in one y-range per strip, and only those ranges are tested. The
// ranges come from a grid of rows shared by the strips (the first entry of each strip at
// or above each row's lower edge), so that finding one costs two divisions, not two
// binary searches. Keypoints that cannot be undistorted are left out.
struct BearingStrips {
  std::vector<double> x, y;
  std::vector<int> keypoint;
  std::vector<int> begin;  // strip s holds the entries [begin[s], begin[s + 1])
  std::vector<double> min_x, max_x;
  double min_y = 0, row_height = 1;
  int rows = 1;
  std::vector<int> row_begin;  // strip s, row r: (rows + 1) * s + r
};

BearingStrips strips_of(const std::vector<std::optional<Eigen::Vector3d>>& bearings) {
  std::vector<int> order;
  for (size_t j = 0; j < bearings.size(); ++j) {
    if (bearings[j]) order.push_back(static_cast<int>(j));
  }
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return bearings[a]->x() < bearings[b]->x(); });
  constexpr int kPerStrip = 200;  // about 30 strips for SIFT's 6000 keypoints
  constexpr int kPerCell = 4;     // entries of a strip per row, on average
  const int count = static_cast<int>(order.size());
  const int strips = std::clamp(count / kPerStrip, 1, 32);
  BearingStrips result;
  result.begin.push_back(0);
  for (int s = 0; s < strips; ++s) {
    const auto first = order.begin() + static_cast<ptrdiff_t>(count) * s / strips;
    const auto last = order.begin() + static_cast<ptrdiff_t>(count) * (s + 1) / strips;
    result.min_x.push_back(first == last ? 0 : bearings[*first]->x());
    result.max_x.push_back(first == last ? 0 : bearings[*(last - 1)]->x());
    std::stable_sort(first, last, [&](int a, int b) { return bearings[a]->y() < bearings[b]->y(); });
    for (auto it = first; it != last; ++it) {
      result.x.push_back(bearings[*it]->x());
      result.y.push_back(bearings[*it]->y());
      result.keypoint.push_back(*it);
    }
    result.begin.push_back(static_cast<int>(result.x.size()));
  }
  if (count == 0) return result;
  const auto [low, high] = std::minmax_element(result.y.begin(), result.y.end());
  result.min_y = *low;
  result.rows = std::max(1, count / (strips * kPerCell));
  result.row_height = *high > *low ? (*high - *low) / result.rows : 1.0;
  for (int s = 0; s < strips; ++s) {
    const double* y = result.y.data();
    for (int r = 0; r <= result.rows; ++r) {
      result.row_begin.push_back(
          r == result.rows ? result.begin[s + 1]
                           : static_cast<int>(std::lower_bound(y + result.begin[s], y + result.begin[s + 1],
                                                               result.min_y + r * result.row_height) -
                                              y));
    }
  }
  return result;
}

// The row of the grid that holds y, clamped to the grid; rows [row_of(low) - 1,
// row_of(high) + 1] hold every entry in [low, high] despite the rounding of the division.
int row_of(const BearingStrips& strips, double y) {
  const double row = std::floor((y - strips.min_y) / strips.row_height);
  return static_cast<int>(std::clamp(row, 0.0, static_cast<double>(strips.rows)));
}

// The entries of strip `s` whose y may put them within `max_residual` of the line
// a x + b y + c = 0 (a superset: the band test decides), as [first, last).
std::pair<int, int> strip_range(const BearingStrips& strips, int s, double a, double b, double c,
                                double max_residual) {
  const int first = strips.begin[s], last = strips.begin[s + 1];
  const double y0 = -(a * strips.min_x[s] + c) / b, y1 = -(a * strips.max_x[s] + c) / b;
  const double half = max_residual / std::abs(b);
  // Far more than the rounding of the band test, so that no keypoint it keeps is missed.
  const double slack = 1e-7 * (1 + std::abs(y0) + std::abs(y1) + half);
  const double low = std::min(y0, y1) - half - slack, high = std::max(y0, y1) + half + slack;
  if (!std::isfinite(low) || !std::isfinite(high)) return {first, last};  // (nearly) parallel to the strips
  // Wholly below or above the grid (by more than a row, far more than rounding).
  if (high < strips.min_y - strips.row_height || low > strips.min_y + (strips.rows + 1) * strips.row_height) {
    return {first, first};
  }
  const int* row_begin = strips.row_begin.data() + static_cast<ptrdiff_t>(strips.rows + 1) * s;
  return {row_begin[std::max(row_of(strips, low) - 1, 0)], row_begin[std::min(row_of(strips, high) + 2, strips.rows)]};
}

// Appends to `hits` the entries (offsets from x, y) whose bearing lies within
// `max_residual` of the line a x + b y + c = 0 (|(a x + b y) + c|, summed as Eigen's dot
// of 3-vectors does), in increasing order. Chunks with none are skipped after one vector
// test. AVX2 without FMA, so the residuals round as the portable build's do.
[[gnu::target_clones("avx2", "default")]] void keypoints_in_band(const double* __restrict x,
                                                                 const double* __restrict y, int count,
                                                                 double a, double b, double c,
                                                                 double max_residual, std::vector<int>& hits) {
  constexpr int kChunk = 16;
  int j0 = 0;
  for (; j0 + kChunk <= count; j0 += kChunk) {
    int any = 0;
    for (int j = j0; j < j0 + kChunk; ++j) any |= std::abs((a * x[j] + b * y[j]) + c) <= max_residual;
    if (!any) continue;
    for (int j = j0; j < j0 + kChunk; ++j) {
      if (std::abs((a * x[j] + b * y[j]) + c) <= max_residual) hits.push_back(j);
    }
  }
  for (; j0 < count; ++j0) {
    if (std::abs((a * x[j0] + b * y[j0]) + c) <= max_residual) hits.push_back(j0);
  }
}

// Squared Euclidean distance of two float rows in eight interleaved sums (so that it
// vectorizes); exact, and equal to a sum in any order, for integer-valued descriptors
// such as OpenCV's SIFT.
[[gnu::target_clones("avx2", "default")]] float squared_distance(const float* __restrict x,
                                                                 const float* __restrict y, int dim) {
  constexpr int kLanes = 8;
  float sums[kLanes] = {};
  int k = 0;
  for (; k + kLanes <= dim; k += kLanes) {
    for (int l = 0; l < kLanes; ++l) {
      const float d = x[k + l] - y[k + l];
      sums[l] += d * d;
    }
  }
  for (; k < dim; ++k) {
    const float d = x[k] - y[k];
    sums[0] += d * d;
  }
  float total = 0;
  for (int l = 0; l < kLanes; ++l) total += sums[l];
  return total;
}

// The same for byte rows (SIFT stored as uint8), in integers: exact, so equal to the
// float path on the same whole numbers.
[[gnu::target_clones("avx2", "default")]] int32_t squared_distance(const uint8_t* __restrict x,
                                                                   const uint8_t* __restrict y, int dim) {
  int32_t sum = 0;
  for (int k = 0; k < dim; ++k) {
    const int32_t d = static_cast<int32_t>(x[k]) - static_cast<int32_t>(y[k]);
    sum += d * d;
  }
  return sum;
}

// Descriptor distance: Euclidean for float and byte rows, Hamming for binary ones.
double descriptor_distance(DescriptorKind kind, const cv::Mat& a, int i, const cv::Mat& b, int j) {
  switch (kind) {
    case DescriptorKind::kBinary: return cv::hal::normHamming(a.ptr<uchar>(i), b.ptr<uchar>(j), a.cols);
    case DescriptorKind::kUint8:
      return std::sqrt(static_cast<double>(squared_distance(a.ptr<uint8_t>(i), b.ptr<uint8_t>(j), a.cols)));
    case DescriptorKind::kFloat: break;
  }
  return std::sqrt(static_cast<double>(squared_distance(a.ptr<float>(i), b.ptr<float>(j), a.cols)));
}

// Both depths of the closest approach of the rays q (from the query centre) and r (from
// the reference centre, both in the query frame) are positive.
bool in_front_of_both(const Eigen::Vector3d& ray_q, const Eigen::Vector3d& center_r, const Eigen::Vector3d& ray_r) {
  const double qq = ray_q.squaredNorm(), qr = ray_q.dot(ray_r), rr = ray_r.squaredNorm();
  const double det = qq * rr - qr * qr;
  if (!(det > 1e-15 * qq * rr)) return false;  // parallel rays meet nowhere in particular
  const double u = (rr * ray_q.dot(center_r) - qr * ray_r.dot(center_r)) / det;
  const double v = (qr * ray_q.dot(center_r) - qq * ray_r.dot(center_r)) / det;
  return u > 0 && v > 0;
}

}  // namespace

void GuidedMatchingOptions::check() const {
  if (!(max_epipolar_distance_px > 0)) {
    fail("guided matching max_epipolar_distance_px: expected > 0, got {}", max_epipolar_distance_px);
  }
  if (!(ratio > 0 && ratio <= 1)) fail("guided matching ratio: expected in (0, 1], got {}", ratio);
}

std::vector<Match> match_along_epipolar_lines(const Features& query, const Camera& query_camera,
                                              const Rigid3d& query_from_world, const Features& reference,
                                              const Camera& reference_camera, const Rigid3d& reference_from_world,
                                              const GuidedMatchingOptions& options) {
  options.check();
  if (query.size() == 0 || reference.size() == 0) return {};
  if (query.descriptor_kind != reference.descriptor_kind || query.descriptors.type() != reference.descriptors.type() ||
      query.descriptors.cols != reference.descriptors.cols) {
    fail("guided matching: query and reference descriptors differ in type or length");
  }
  const Rigid3d query_from_reference = query_from_world * reference_from_world.inverse();
  const Eigen::Matrix3d R = query_from_reference.rotation.toRotationMatrix();
  const Eigen::Vector3d t = query_from_reference.translation;
  const Eigen::Matrix3d E = skew(t) * R;  // x_qᵀ E x_r = 0
  const double fx = reference_camera.focal_x(), fy = reference_camera.focal_y();

  const auto query_bearings = bearings(query, query_camera);
  const auto reference_bearings = bearings(reference, reference_camera);
  const BearingStrips reference_strips = strips_of(reference_bearings);
  // Reference bearings in the query's frame, for the cheirality test.
  std::vector<Eigen::Vector3d> reference_rays(reference.size(), Eigen::Vector3d::Zero());
  for (size_t j = 0; j < reference.size(); ++j) {
    if (reference_bearings[j]) reference_rays[j] = R * *reference_bearings[j];
  }
  const cv::Mat query_descriptors = query.descriptors.isContinuous() ? query.descriptors : query.descriptors.clone();
  const cv::Mat reference_descriptors =
      reference.descriptors.isContinuous() ? reference.descriptors : reference.descriptors.clone();
  const Eigen::Vector3d center_r_in_query = t;  // reference centre seen from the query: R·0 + t

  // Best query keypoint per reference keypoint, for the mutual check.
  constexpr double kInfinity = std::numeric_limits<double>::infinity();
  struct Candidate {
    int reference = -1;
    double d1 = kInfinity, d2 = kInfinity;
  };
  std::vector<Candidate> best(query.size());
  std::vector<double> reference_best(reference.size(), kInfinity);
  std::vector<int> reference_best_query(reference.size(), -1);
  std::vector<int> in_band, in_strip;
  for (size_t i = 0; i < query.size(); ++i) {
    if (!query_bearings[i]) continue;
    const Eigen::Vector3d line = E.transpose() * *query_bearings[i];  // in reference normalized coordinates
    const double norm = std::hypot(line.x() / fx, line.y() / fy);
    if (!(norm > 0)) continue;
    const double max_residual = options.max_epipolar_distance_px * norm;
    Candidate& candidate = best[i];
    in_band.clear();
    for (size_t strip = 0; strip + 1 < reference_strips.begin.size(); ++strip) {
      const auto [first, last] =
          strip_range(reference_strips, static_cast<int>(strip), line.x(), line.y(), line.z(), max_residual);
      in_strip.clear();
      keypoints_in_band(reference_strips.x.data() + first, reference_strips.y.data() + first, last - first, line.x(),
                        line.y(), line.z(), max_residual, in_strip);
      for (const int entry : in_strip) in_band.push_back(reference_strips.keypoint[first + entry]);
    }
    for (const int j : in_band) {
      if (!in_front_of_both(*query_bearings[i], center_r_in_query, reference_rays[j])) continue;
      const double d =
          descriptor_distance(query.descriptor_kind, query_descriptors, static_cast<int>(i), reference_descriptors, j);
      // Ties keep the first keypoint, as an exhaustive scan in keypoint order would.
      if (d < candidate.d1 || (d == candidate.d1 && static_cast<int>(j) < candidate.reference)) {
        candidate.d2 = candidate.d1;
        candidate.d1 = d;
        candidate.reference = static_cast<int>(j);
      } else if (d < candidate.d2) {
        candidate.d2 = d;
      }
      if (d < reference_best[j]) {
        reference_best[j] = d;
        reference_best_query[j] = static_cast<int>(i);
      }
    }
  }

  std::vector<Match> matches;
  for (size_t i = 0; i < query.size(); ++i) {
    const Candidate& candidate = best[i];
    if (candidate.reference < 0) continue;
    if (reference_best_query[candidate.reference] != static_cast<int>(i)) continue;
    if (!(candidate.d1 < options.ratio * candidate.d2)) continue;
    const float confidence =
        std::isfinite(candidate.d2) && candidate.d2 > 0 ? static_cast<float>(1 - candidate.d1 / candidate.d2) : 1.0f;
    matches.push_back({static_cast<int>(i), candidate.reference, confidence});
  }
  std::stable_sort(matches.begin(), matches.end(),
                   [](const Match& a, const Match& b) { return a.confidence > b.confidence; });
  return matches;
}

}  // namespace obscura
