#include "obscura/estimators/chance_inliers.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "obscura/util/error.h"

namespace obscura {
namespace {

double log_binomial(int n, int k) { return std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0); }

}  // namespace

int fewest_inliers_beyond_chance(int num_correspondences, int sample_size, double inlier_probability) {
  if (num_correspondences < 1) fail("chance inliers: num_correspondences: expected >= 1, got {}", num_correspondences);
  if (sample_size < 1) fail("chance inliers: sample_size: expected >= 1, got {}", sample_size);
  if (!(inlier_probability > 0 && inlier_probability <= 1)) {
    fail("chance inliers: inlier_probability: expected in (0, 1], got {}", inlier_probability);
  }
  const int n = num_correspondences;
  const double log_p = std::log(inlier_probability);
  for (int k = sample_size + 1; k <= n; ++k) {
    const double log_nfa =
        std::log(n - sample_size) + log_binomial(n, k) + log_binomial(k, sample_size) + (k - sample_size) * log_p;
    if (log_nfa < 0) return k;
  }
  return std::max(n, sample_size) + 1;
}

double reprojection_inlier_probability(double max_error_px, int width, int height) {
  if (!(max_error_px > 0)) fail("chance inliers: max_error_px: expected > 0, got {}", max_error_px);
  if (width < 1 || height < 1) fail("chance inliers: image size: expected >= 1 x 1, got {} x {}", width, height);
  return std::min(1.0, std::numbers::pi * max_error_px * max_error_px / (static_cast<double>(width) * height));
}

}  // namespace obscura
