#include "obscura/solvers/sturm.h"

#include <algorithm>
#include <cmath>

namespace obscura {
namespace {

constexpr int kMaxLength = kSturmMaxDegree + 1;

// The Sturm sequence of a polynomial, stored so that evaluating all of it at a point
// costs about one Horner pass: with every member scaled to unit max-norm,
// N_{k-1} = Q_k N_k - s_k N_{k+1}, and only the quotients Q_k (linear for a generic
// polynomial), the scales s_k and the last two members are kept.
struct SturmSequence {
  int length = 0;                                   // members N_0 .. N_{length-1}
  double quotient[kMaxLength][kMaxLength] = {};     // Q_k, ascending powers
  int quotient_degree[kMaxLength] = {};
  double scale[kMaxLength] = {};                    // s_k
  double tail[2][kMaxLength] = {};                  // N_{length-2}, N_{length-1}
  int tail_degree[2] = {};
  int leading_sign[kMaxLength] = {};
  int degree[kMaxLength] = {};
};

double horner(const double* c, int degree, double x) {
  double value = c[degree];
  for (int i = degree - 1; i >= 0; --i) value = value * x + c[i];
  return value;
}

double max_abs(const double* c, int degree) {
  double m = 0;
  for (int i = 0; i <= degree; ++i) m = std::max(m, std::abs(c[i]));
  return m;
}

void build_sequence(const double* monic, int n, SturmSequence* seq) {
  double previous[kMaxLength], current[kMaxLength];
  int previous_degree = n, current_degree = n - 1;
  std::copy(monic, monic + n + 1, previous);
  for (int i = 1; i <= n; ++i) current[i - 1] = i * monic[i];
  const double derivative_scale = max_abs(current, current_degree);
  for (int i = 0; i <= current_degree; ++i) current[i] /= derivative_scale;

  seq->degree[0] = n;
  seq->leading_sign[0] = 1;
  seq->degree[1] = current_degree;
  seq->leading_sign[1] = current[current_degree] > 0 ? 1 : -1;
  int k = 1;
  while (true) {
    if (current_degree == 0) break;
    // previous = Q * current + remainder.
    double remainder[kMaxLength];
    std::copy(previous, previous + previous_degree + 1, remainder);
    const int qd = previous_degree - current_degree;
    double* q = seq->quotient[k];
    for (int j = qd; j >= 0; --j) {
      const double coefficient = remainder[j + current_degree] / current[current_degree];
      q[j] = coefficient;
      for (int i = 0; i <= current_degree; ++i) remainder[i + j] -= coefficient * current[i];
    }
    seq->quotient_degree[k] = qd;
    int remainder_degree = current_degree - 1;
    const double reference = max_abs(previous, previous_degree);
    while (remainder_degree >= 0 && std::abs(remainder[remainder_degree]) <= 1e-14 * reference) --remainder_degree;
    if (remainder_degree < 0) break;  // `current` divides `previous`: a multiple root
    const double s = max_abs(remainder, remainder_degree);
    seq->scale[k] = s;
    std::copy(current, current + current_degree + 1, previous);
    previous_degree = current_degree;
    for (int i = 0; i <= remainder_degree; ++i) current[i] = -remainder[i] / s;
    current_degree = remainder_degree;
    ++k;
    seq->degree[k] = current_degree;
    seq->leading_sign[k] = current[current_degree] > 0 ? 1 : -1;
  }
  seq->length = k + 1;
  std::copy(previous, previous + previous_degree + 1, seq->tail[0]);
  std::copy(current, current + current_degree + 1, seq->tail[1]);
  seq->tail_degree[0] = previous_degree;
  seq->tail_degree[1] = current_degree;
}

int count_sign_changes(const int* signs, int length) {
  int changes = 0, last = 0;
  for (int i = 0; i < length; ++i) {
    if (signs[i] == 0) continue;
    if (last != 0 && signs[i] != last) ++changes;
    last = signs[i];
  }
  return changes;
}

int sign_changes_at(const SturmSequence& seq, double x) {
  const int m = seq.length - 1;
  double next = horner(seq.tail[1], seq.tail_degree[1], x);     // N_m
  double current = horner(seq.tail[0], seq.tail_degree[0], x);  // N_{m-1}
  int signs[kMaxLength];
  signs[m] = (next > 0) - (next < 0);
  signs[m - 1] = (current > 0) - (current < 0);
  for (int k = m - 1; k >= 1; --k) {
    const double value = horner(seq.quotient[k], seq.quotient_degree[k], x) * current - seq.scale[k] * next;
    next = current;
    current = value;
    signs[k - 1] = (value > 0) - (value < 0);
  }
  return count_sign_changes(signs, seq.length);
}

int sign_changes_at_infinity(const SturmSequence& seq, bool positive) {
  int signs[kMaxLength];
  for (int k = 0; k < seq.length; ++k) {
    signs[k] = seq.leading_sign[k] * ((positive || seq.degree[k] % 2 == 0) ? 1 : -1);
  }
  return count_sign_changes(signs, seq.length);
}

// The one root of p in (a, b]: Newton steps while they stay inside the bracket and at
// least halve the step, bisection otherwise (so a far-off start cannot stall Newton).
double polish_root(const SturmSequence& seq, const double* p, int n, double a, double b) {
  auto evaluate = [&](double x, double* f, double* df) {
    double value = p[n], derivative = 0;
    for (int i = n - 1; i >= 0; --i) {
      derivative = derivative * x + value;
      value = value * x + p[i];
    }
    *f = value;
    *df = derivative;
  };
  double fa, fb, unused;
  evaluate(a, &fa, &unused);
  evaluate(b, &fb, &unused);
  if (fb == 0) return b;
  if ((fa > 0) == (fb > 0)) {
    // No sign change: a root of even multiplicity. The Sturm count still changes at it.
    const int changes_b = sign_changes_at(seq, b);
    for (int iteration = 0; iteration < 200 && b - a > 1e-15 * std::max(1.0, std::abs(a)); ++iteration) {
      const double mid = 0.5 * (a + b);
      if (sign_changes_at(seq, mid) > changes_b) {
        a = mid;
      } else {
        b = mid;
      }
    }
    return 0.5 * (a + b);
  }
  double x = 0.5 * (a + b);
  double step = b - a, previous_step = step;
  double f, df;
  evaluate(x, &f, &df);
  for (int iteration = 0; iteration < 200; ++iteration) {
    if (f == 0) return x;
    if ((f > 0) == (fa > 0)) {
      a = x;
      fa = f;
    } else {
      b = x;
    }
    const bool newton_leaves_bracket = !((x - f / df) > a && (x - f / df) < b);
    const double scale = std::max(1.0, std::abs(x));
    if (newton_leaves_bracket || std::abs(2 * f) > std::abs(previous_step * df)) {
      previous_step = step;
      step = 0.5 * (b - a);
      x = a + step;
      if (step <= 1e-15 * scale) return x;
    } else {
      previous_step = step;
      step = f / df;
      x -= step;
      // Newton converges quadratically: after a step of 1e-7 the error is ~1e-14 relative,
      // and one more evaluation would not change the 5-point solutions measurably.
      if (std::abs(step) <= 1e-7 * scale) return x;
    }
    evaluate(x, &f, &df);
  }
  return x;
}

}  // namespace

int real_roots_sturm(const double* coefficients, int degree, double* roots) {
  // Out-of-range degrees have no sequence to build; the guard also lets the compiler bound
  // every copy below.
  if (degree < 1 || degree > kSturmMaxDegree) return 0;
  const int n = degree;
  double p[kMaxLength];
  for (int i = 0; i <= n; ++i) p[i] = coefficients[i] / coefficients[n];
  if (n == 1) {
    roots[0] = -p[0];
    return std::isfinite(roots[0]) ? 1 : 0;
  }
  for (int i = 0; i <= n; ++i) {
    if (!std::isfinite(p[i])) return 0;
  }
  SturmSequence seq;
  build_sequence(p, n, &seq);

  // Fujiwara's bound, |root| <= 2 max_k |p[n-k]|^(1/k) (with p[0] halved), rounded up to
  // a power of two through the binary exponents so that it costs no pow(). It is far
  // tighter than Cauchy's 1 + max |p[i]|, which saves many bisections.
  int max_exponent = -1074;
  for (int k = 1; k <= n; ++k) {
    const double magnitude = std::abs(p[n - k]) * (k == n ? 0.5 : 1.0);
    if (magnitude == 0) continue;
    int exponent;
    std::frexp(magnitude, &exponent);  // magnitude < 2^exponent
    const int root_exponent = exponent >= 0 ? (exponent + k - 1) / k : -((-exponent) / k);
    max_exponent = std::max(max_exponent, root_exponent);
  }
  const double bound = std::ldexp(1.0, max_exponent + 1);

  struct Interval {
    double a, b;
    int changes_a, changes_b, depth;
  };
  constexpr int kMaxDepth = 60;
  Interval stack[kMaxDepth + 2];
  int top = 0;
  stack[top++] = {-bound, bound, sign_changes_at_infinity(seq, false), sign_changes_at_infinity(seq, true), 0};
  int num_roots = 0;
  while (top > 0 && num_roots < n) {
    const Interval interval = stack[--top];
    const int count = interval.changes_a - interval.changes_b;
    if (count <= 0) continue;
    if (count == 1) {
      roots[num_roots++] = polish_root(seq, p, n, interval.a, interval.b);
      continue;
    }
    const double mid = 0.5 * (interval.a + interval.b);
    if (interval.depth >= kMaxDepth || mid <= interval.a || mid >= interval.b) {
      roots[num_roots++] = mid;  // a cluster narrower than we can resolve
      continue;
    }
    const int changes_mid = sign_changes_at(seq, mid);
    // Right half first, so the left one is popped first and roots come out ascending.
    stack[top++] = {mid, interval.b, changes_mid, interval.changes_b, interval.depth + 1};
    stack[top++] = {interval.a, mid, interval.changes_a, changes_mid, interval.depth + 1};
  }
  return num_roots;
}

}  // namespace obscura
