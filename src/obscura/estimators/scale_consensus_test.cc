#include "obscura/estimators/scale_consensus.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "obscura/geometry/skew.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

Eigen::Matrix3d random_rotation(Random& random) {
  return Eigen::Quaterniond(random.normal(), random.normal(), random.normal(), random.normal()).normalized().toRotationMatrix();
}

bool covered(const std::vector<ScaleEvent>& events, double s) {
  int covering = 0;
  for (size_t i = 0; i < events.size(); ++i) {
    if (events[i].change < 0) continue;
    // An opening is followed by its closing when the interval is bounded.
    const double hi = i + 1 < events.size() && events[i + 1].change < 0 ? events[i + 1].scale
                                                                          : std::numeric_limits<double>::infinity();
    covering += s > events[i].scale && s < hi;
  }
  return covering > 0;
}

// The intervals are exactly where E0 + s E1 gives a squared Sampson error below the
// threshold, for random geometry and random correspondences, checked on a grid of s.
TEST(ScaleConsensus, IntervalsAreWhereTheSampsonErrorIsBelowTheThreshold) {
  Random random(3);
  const SampsonWeights weights{1 / 640000.0, 1 / 640000.0, 1 / 810000.0, 1 / 810000.0};
  const double threshold2 = 4.0;
  int inside = 0, outside = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Matrix3d R = random_rotation(random);
    const Eigen::Vector3d t = Eigen::Vector3d(random.normal(), random.normal(), random.normal()).normalized();
    const Eigen::Vector3d t_ab(random.normal(), random.normal(), random.normal());
    const Eigen::Matrix3d R_query_b = R * random_rotation(random);
    const Eigen::Matrix3d E0 = skew(R * t_ab) * R_query_b, E1 = skew(t) * R_query_b;
    const Eigen::Vector3d first(random.uniform(-0.6, 0.6), random.uniform(-0.5, 0.5), 1);
    // Half the correspondences lie on the epipolar line of a true scale, so that some
    // intervals are short and some are not.
    Eigen::Vector3d second(random.uniform(-0.6, 0.6), random.uniform(-0.5, 0.5), 1);
    if (trial % 2 == 0) {
      const Eigen::Vector3d line = (E0 + random.uniform(0.2, 5) * E1) * first;
      second.y() = -(line.x() * second.x() + line.z()) / line.y();
    }
    std::vector<ScaleEvent> events;
    const int count = append_inlier_scales(E0, E1, weights, first, second, threshold2, &events);
    ASSERT_LE(count, 2);
    for (int k = 1; k <= 400; ++k) {
      const double s = 0.025 * k;
      const double error2 = squared_sampson(E0 + s * E1, weights, first, second);
      // Skip grid points that fall on an interval's end to rounding.
      if (std::abs(error2 - threshold2) < 1e-6 * threshold2) continue;
      EXPECT_EQ(covered(events, s), error2 < threshold2) << "trial " << trial << " s " << s << " error² " << error2;
      (error2 < threshold2 ? inside : outside)++;
    }
  }
  EXPECT_GT(inside, 1000);
  EXPECT_GT(outside, 1000);
}

TEST(ScaleConsensus, TheMostCoveredBoundedStretchGivesTheScale) {
  std::vector<ScaleEvent> events = {{1, +1}, {3, -1}, {2, +1}, {4, -1}, {2.5, +1}, {5, -1}, {6, +1}, {7, -1}};
  const std::optional<ScaleConsensus> consensus = scale_of_most_intervals(&events);
  ASSERT_TRUE(consensus);
  EXPECT_DOUBLE_EQ(consensus->scale, 2.75);
  EXPECT_EQ(consensus->support, 3);

  // Open intervals that only touch do not overlap.
  std::vector<ScaleEvent> touching = {{2, +1}, {3, -1}, {1, +1}, {2, -1}};
  EXPECT_EQ(scale_of_most_intervals(&touching)->support, 1);

  // When the most matches agree with every large scale, they do not fix it.
  std::vector<ScaleEvent> unbounded = {{1, +1}, {2, +1}, {0.5, +1}, {0.8, -1}};
  EXPECT_FALSE(scale_of_most_intervals(&unbounded));
  std::vector<ScaleEvent> none;
  EXPECT_FALSE(scale_of_most_intervals(&none));
}

}  // namespace
}  // namespace obscura
