#include "obscura/estimators/scale_consensus.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace obscura {
namespace {

constexpr double kUnbounded = std::numeric_limits<double>::infinity();

// Appends (lo, hi) ∩ (0, ∞) when not empty.
int append_positive(double lo, double hi, std::vector<ScaleEvent>* events) {
  lo = std::max(lo, 0.0);
  if (!(hi > lo)) return 0;
  events->push_back({lo, +1});
  if (hi < kUnbounded) events->push_back({hi, -1});
  return 1;
}

}  // namespace

int append_inlier_scales(const Eigen::Matrix3d& E0, const Eigen::Matrix3d& E1, const SampsonWeights& weights,
                         const Eigen::Vector3d& first, const Eigen::Vector3d& second, double threshold2,
                         std::vector<ScaleEvent>* events) {
  // c(s) = c0 + s c1 and g(s) = g0 + 2 g1 s + g2 s², as squared_sampson defines them.
  const Eigen::Vector3d u = E0 * first, v = E1 * first;
  const Eigen::Vector3d p = E0.transpose() * second, q = E1.transpose() * second;
  const double c0 = second.dot(u), c1 = second.dot(v);
  const double g0 = weights.second_x * u.x() * u.x() + weights.second_y * u.y() * u.y() +
                    weights.first_x * p.x() * p.x() + weights.first_y * p.y() * p.y();
  const double g1 = weights.second_x * u.x() * v.x() + weights.second_y * u.y() * v.y() +
                    weights.first_x * p.x() * q.x() + weights.first_y * p.y() * q.y();
  const double g2 = weights.second_x * v.x() * v.x() + weights.second_y * v.y() * v.y() +
                    weights.first_x * q.x() * q.x() + weights.first_y * q.y() * q.y();
  // Inlier where a s² + 2 b s + c < 0.
  const double a = c1 * c1 - threshold2 * g2;
  const double b = c0 * c1 - threshold2 * g1;
  const double c = c0 * c0 - threshold2 * g0;
  if (!std::isfinite(a) || !std::isfinite(b) || !std::isfinite(c)) return 0;
  if (a == 0) {
    if (b > 0) return append_positive(0, -c / (2 * b), events);
    if (b < 0) return append_positive(-c / (2 * b), kUnbounded, events);
    return c < 0 ? append_positive(0, kUnbounded, events) : 0;
  }
  const double discriminant = b * b - a * c;
  if (!(discriminant > 0)) {
    // No sign change: inlier everywhere when the parabola opens downwards, else nowhere.
    return a < 0 ? append_positive(0, kUnbounded, events) : 0;
  }
  // The roots without cancellation: q / a and c / q with q = -(b + sign(b) √D).
  const double root = -(b + std::copysign(std::sqrt(discriminant), b));
  const double r1 = std::min(root / a, c / root), r2 = std::max(root / a, c / root);
  if (a > 0) return append_positive(r1, r2, events);
  return append_positive(0, r1, events) + append_positive(r2, kUnbounded, events);
}

std::optional<ScaleConsensus> scale_of_most_intervals(std::vector<ScaleEvent>* events) {
  // Closings first at equal scales: open intervals that only touch do not overlap.
  std::sort(events->begin(), events->end(), [](const ScaleEvent& x, const ScaleEvent& y) {
    return x.scale < y.scale || (x.scale == y.scale && x.change < y.change);
  });
  int covering = 0, best = 0;
  size_t best_at = 0;
  for (size_t i = 0; i < events->size(); ++i) {
    covering += (*events)[i].change;
    if (covering > best) {
      best = covering;
      best_at = i;
    }
  }
  if (best == 0 || best_at + 1 == events->size()) return std::nullopt;
  return ScaleConsensus{0.5 * ((*events)[best_at].scale + (*events)[best_at + 1].scale), best};
}

}  // namespace obscura
