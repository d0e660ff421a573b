#include "obscura/solvers/sturm.h"

#include <algorithm>
#include <vector>

#include <gtest/gtest.h>

#include "obscura/util/random.h"

namespace obscura {
namespace {

// Coefficients (ascending) of leading * Π (x - r_i) * Π (x² + q_j) for q_j > 0.
std::vector<double> from_roots(const std::vector<double>& roots, const std::vector<double>& complex_pairs, double leading) {
  std::vector<double> c = {leading};
  auto multiply = [&](const std::vector<double>& factor) {
    std::vector<double> out(c.size() + factor.size() - 1, 0.0);
    for (size_t i = 0; i < c.size(); ++i) {
      for (size_t j = 0; j < factor.size(); ++j) out[i + j] += c[i] * factor[j];
    }
    c = out;
  };
  for (double r : roots) multiply({-r, 1});
  for (double q : complex_pairs) multiply({q, 0, 1});
  return c;
}

TEST(Sturm, FindsEveryRealRootOfRandomPolynomials) {
  Random random(5);
  for (int trial = 0; trial < 2000; ++trial) {
    const int num_pairs = static_cast<int>(random.uniform_index(6));
    const int num_real = static_cast<int>(random.uniform_index(11 - 2 * num_pairs));
    if (num_real + 2 * num_pairs == 0) continue;
    std::vector<double> roots;
    for (int i = 0; i < num_real; ++i) roots.push_back(random.uniform(-20, 20));
    std::sort(roots.begin(), roots.end());
    bool separated = true;
    for (size_t i = 1; i < roots.size(); ++i) separated = separated && roots[i] - roots[i - 1] > 1e-3;
    if (!separated) continue;
    std::vector<double> pairs;
    for (int i = 0; i < num_pairs; ++i) pairs.push_back(random.uniform(0.1, 10));
    const std::vector<double> c = from_roots(roots, pairs, random.uniform(0.5, 3) * (random.uniform() < 0.5 ? -1 : 1));
    double found[kSturmMaxDegree];
    const int degree = static_cast<int>(c.size()) - 1;
    const int n = real_roots_sturm(c.data(), degree, found);
    ASSERT_EQ(n, num_real) << "degree " << degree;
    for (int i = 0; i < n; ++i) EXPECT_NEAR(found[i], roots[i], 1e-7 * std::max(1.0, std::abs(roots[i])));
  }
}

TEST(Sturm, ReportsADoubleRootOnceAndNoRootsForPositivePolynomials) {
  const std::vector<double> double_root = from_roots({2, 2, -1}, {}, 1);
  double found[kSturmMaxDegree];
  const int n = real_roots_sturm(double_root.data(), 3, found);
  ASSERT_EQ(n, 2);
  EXPECT_NEAR(found[0], -1, 1e-9);
  EXPECT_NEAR(found[1], 2, 1e-6);
  const std::vector<double> positive = from_roots({}, {1, 2, 3}, 2);
  EXPECT_EQ(real_roots_sturm(positive.data(), 6, found), 0);
}

TEST(Sturm, RefusesDegreesItHasNoRoomFor) {
  const std::vector<double> many_roots = from_roots({-5, -4, -3, -2, -1, 1, 2, 3, 4, 5, 6}, {}, 1);
  ASSERT_EQ(many_roots.size(), static_cast<size_t>(kSturmMaxDegree + 2));
  double found[kSturmMaxDegree + 1];
  EXPECT_EQ(real_roots_sturm(many_roots.data(), kSturmMaxDegree + 1, found), 0);
  EXPECT_EQ(real_roots_sturm(many_roots.data(), 0, found), 0);
  EXPECT_EQ(real_roots_sturm(many_roots.data(), -3, found), 0);
}

}  // namespace
}  // namespace obscura
