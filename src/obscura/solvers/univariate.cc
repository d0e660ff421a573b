#include "obscura/solvers/univariate.h"

#include <algorithm>
#include <cmath>

namespace obscura {

int solve_quadratic_real(double a, double b, double c, double roots[2]) {
  if (a == 0) {
    if (b == 0) return 0;
    roots[0] = -c / b;
    return 1;
  }
  const double discriminant = b * b - 4 * a * c;
  if (discriminant < 0) return 0;
  const double q = -0.5 * (b + std::copysign(std::sqrt(discriminant), b));
  roots[0] = q / a;
  if (q == 0) return 1;  // b = c = 0: a double root at 0
  roots[1] = c / q;
  return 2;
}

int solve_cubic_real(double a, double b, double c, double d, double roots[3]) {
  const double scale = std::max({std::abs(a), std::abs(b), std::abs(c), std::abs(d)});
  if (!(scale > 0)) return 0;
  if (std::abs(a) <= 1e-12 * scale) return solve_quadratic_real(b, c, d, roots);
  // x = s - b/3 turns x³ + B x² + C x + D into the depressed s³ + p s + q.
  const double inverse_a = 1 / a;
  const double B = b * inverse_a, C = c * inverse_a, D = d * inverse_a;
  const double shift = B * (1.0 / 3);
  const double p = C - B * shift;
  const double q = 2 * shift * shift * shift - C * shift + D;
  const double half_q = 0.5 * q, third_p = p * (1.0 / 3);
  const double discriminant = half_q * half_q + third_p * third_p * third_p;
  int n;
  if (discriminant > 0) {
    // Cardano, s = u + v with u v = -p/3: one cube root, taken on the side of -q/2 where
    // adding the square root does not cancel.
    const double root = std::sqrt(discriminant);
    const double u = std::cbrt(-half_q - std::copysign(root, half_q));
    roots[0] = u - third_p / u - shift;
    n = 1;
  } else if (third_p == 0) {
    roots[0] = -shift;
    n = 1;
  } else {
    // Three real roots: the largest, s1 = 2 r cos(θ/3) in Viète's trigonometric form, then
    // the other two from s² + s1 s + (s1² + p) = 0, which saves two cosines.
    const double r = std::sqrt(-third_p);
    const double cosine = std::clamp(-half_q / (r * r * r), -1.0, 1.0);
    const double s1 = 2 * r * std::cos(std::acos(cosine) / 3);
    const double s2 = -0.5 * (s1 + std::sqrt(std::max(0.0, -3 * s1 * s1 - 4 * p)));  // s1 >= r > 0: no cancellation, s2 < 0
    const double product = s1 * s1 + p;
    roots[0] = s1 - shift;
    roots[1] = s2 - shift;
    roots[2] = product / s2 - shift;
    n = 3;
  }
  for (int i = 0; i < n; ++i) {
    double x = roots[i];
    double f = ((x + B) * x + C) * x + D;
    for (int iteration = 0; iteration < 2 && f != 0; ++iteration) {
      const double df = (3 * x + 2 * B) * x + C;
      const double next = x - f / df;
      const double f_next = ((next + B) * next + C) * next + D;
      if (!(std::abs(f_next) < std::abs(f))) break;  // at rounding level, or near a double root
      x = next;
      f = f_next;
    }
    roots[i] = x;
  }
  return n;
}

}  // namespace obscura
