#pragma once

namespace obscura {

// The largest polynomial degree real_roots_sturm accepts.
inline constexpr int kSturmMaxDegree = 10;

// Real roots of c[0] + c[1] x + ... + c[degree] x^degree (degree <= kSturmMaxDegree,
// c[degree] != 0), isolated by bisection on a Sturm sequence and polished by safeguarded
// Newton steps. Writes them in ascending order to `roots` (room for `degree` values) and
// returns their number (0 for a degree outside 1..kSturmMaxDegree). A multiple root is
// reported once. No heap allocation.
int real_roots_sturm(const double* coefficients, int degree, double* roots);

}  // namespace obscura
