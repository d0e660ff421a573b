#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "obscura/estimators/sampson_error.h"

namespace obscura {

// The scale of a relative pose known up to scale, found by consensus instead of by one
// sampled match. When a query's pose relative to reference A is (R, s t) with s unknown,
// its essential matrix with any other posed reference B is affine in s:
// E(s) = E0 + s E1, with E0 = [R t_ab]× R R_ab and E1 = [t]× R R_ab (a_from_b = (R_ab, t_ab)).
// A match with B is then an inlier (squared Sampson error below a threshold) on at most
// two intervals of s, because c(s)² < T g(s) is a quadratic inequality in s. The scale
// most matches agree on is the point covered by the most intervals.

// One end of an interval of scales: +1 where it opens, -1 where it closes.
struct ScaleEvent {
  double scale;
  int change;
};

// Appends to `events` the intervals of s > 0 on which the match (first: reference B,
// second: query) has a squared Sampson error below `threshold2` for E0 + s E1. An
// interval that does not close (the match agrees with E1 alone, as s grows without
// bound) only opens. Returns the number of intervals appended (0 .. 2).
int append_inlier_scales(const Eigen::Matrix3d& E0, const Eigen::Matrix3d& E1, const SampsonWeights& weights,
                         const Eigen::Vector3d& first, const Eigen::Vector3d& second, double threshold2,
                         std::vector<ScaleEvent>* events);

struct ScaleConsensus {
  double scale = 0;
  int support = 0;  // intervals that cover it
};

// The middle of the bounded stretch of s that the most intervals cover (sorts `events`).
// Nothing when no interval is given, or when the best stretch is unbounded: then every
// large enough scale fits as well, and the matches do not fix it.
std::optional<ScaleConsensus> scale_of_most_intervals(std::vector<ScaleEvent>* events);

}  // namespace obscura
