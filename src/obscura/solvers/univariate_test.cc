#include "obscura/solvers/univariate.h"

#include <algorithm>
#include <vector>

#include <gtest/gtest.h>

#include "obscura/util/random.h"

namespace obscura {
namespace {

std::vector<double> sorted(const double* roots, int n) {
  std::vector<double> v(roots, roots + n);
  std::sort(v.begin(), v.end());
  return v;
}

TEST(SolveQuadratic, RootsOfKnownFactorsAndDegenerateCases) {
  double roots[2];
  ASSERT_EQ(solve_quadratic_real(2, -2, -12, roots), 2);  // 2 (x - 3)(x + 2)
  EXPECT_EQ(sorted(roots, 2), (std::vector<double>{-2, 3}));
  EXPECT_EQ(solve_quadratic_real(1, 0, 1, roots), 0);
  ASSERT_EQ(solve_quadratic_real(0, 2, -1, roots), 1);
  EXPECT_DOUBLE_EQ(roots[0], 0.5);
  EXPECT_EQ(solve_quadratic_real(0, 0, 1, roots), 0);
}

// Cubics built from random real roots, both with three real roots (the trigonometric
// branch) and with one real root and a complex pair (Cardano's branch).
TEST(SolveCubic, RecoversRandomRootsInBothBranches) {
  Random random(7);
  for (int trial = 0; trial < 2000; ++trial) {
    const double scale = random.uniform(0.1, 10);
    double r[3] = {random.uniform(-10, 10), random.uniform(-10, 10), random.uniform(-10, 10)};
    // a (x - r0)(x - r1)(x - r2)
    const double a = random.uniform(0.5, 2) * (random.uniform() < 0.5 ? -1 : 1) * scale;
    double roots[3];
    int n = solve_cubic_real(a, -a * (r[0] + r[1] + r[2]), a * (r[0] * r[1] + r[0] * r[2] + r[1] * r[2]), -a * r[0] * r[1] * r[2], roots);
    const std::vector<double> expected = sorted(r, 3);
    const double spread = std::min(expected[1] - expected[0], expected[2] - expected[1]);
    if (spread > 1e-3) {
      ASSERT_EQ(n, 3);
      const std::vector<double> found = sorted(roots, 3);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(found[i], expected[i], 1e-8 * (1 + std::abs(expected[i])) / spread);
    }
    // a (x - r0)(x² - 2 u x + u² + v²) with v != 0: one real root.
    const double u = random.uniform(-10, 10), v = random.uniform(0.1, 10);
    const double s = u * u + v * v;
    n = solve_cubic_real(a, -a * (r[0] + 2 * u), a * (s + 2 * u * r[0]), -a * r[0] * s, roots);
    ASSERT_EQ(n, 1);
    EXPECT_NEAR(roots[0], r[0], 1e-9 * (1 + std::abs(r[0])));
  }
}

TEST(SolveCubic, DegenerateLeadingCoefficientFallsBackToTheQuadratic) {
  double roots[3];
  ASSERT_EQ(solve_cubic_real(0, 1, -5, 6, roots), 2);
  EXPECT_EQ(sorted(roots, 2), (std::vector<double>{2, 3}));
  EXPECT_EQ(solve_cubic_real(0, 0, 0, 0, roots), 0);
  ASSERT_EQ(solve_cubic_real(1, 0, 0, 0, roots), 1);  // x³: a triple root at 0
  EXPECT_EQ(roots[0], 0);
}

}  // namespace
}  // namespace obscura
