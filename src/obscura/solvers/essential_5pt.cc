#include "obscura/solvers/essential_5pt.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Geometry>

#include "obscura/solvers/sturm.h"

namespace obscura {
namespace {

// E = x E1 + y E2 + z E3 + E4 over the null space of the epipolar constraints. Each
// entry of E is linear in (x, y, z, 1); the ten cubic constraints are expanded over
// the twenty monomials below, in Nistér's order, which puts the monomials that the
// elimination removes first and makes rows e..j pair up as (x²z, x²), (y²z, y²),
// (xyz, xy).
struct Monomial {
  int x, y, z;
};
constexpr std::array<Monomial, 20> kCubicMonomials = {{
    {3, 0, 0}, {0, 3, 0}, {2, 1, 0}, {1, 2, 0}, {2, 0, 1}, {2, 0, 0}, {0, 2, 1}, {0, 2, 0}, {1, 1, 1}, {1, 1, 0},
    {1, 0, 2}, {1, 0, 1}, {1, 0, 0}, {0, 1, 2}, {0, 1, 1}, {0, 1, 0}, {0, 0, 3}, {0, 0, 2}, {0, 0, 1}, {0, 0, 0},
}};
// Linear monomials: x, y, z, 1.
constexpr std::array<Monomial, 4> kLinearMonomials = {{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, 0, 0}}};
constexpr std::array<Monomial, 10> kQuadraticMonomials = {{
    {2, 0, 0}, {1, 1, 0}, {1, 0, 1}, {1, 0, 0}, {0, 2, 0}, {0, 1, 1}, {0, 1, 0}, {0, 0, 2}, {0, 0, 1}, {0, 0, 0},
}};

template <size_t N>
constexpr int index_of(const std::array<Monomial, N>& monomials, Monomial m) {
  for (size_t i = 0; i < N; ++i) {
    if (monomials[i].x == m.x && monomials[i].y == m.y && monomials[i].z == m.z) return static_cast<int>(i);
  }
  return -1;
}

template <size_t A, size_t B, size_t C>
constexpr std::array<std::array<int, B>, A> product_table(const std::array<Monomial, A>& a, const std::array<Monomial, B>& b,
                                                           const std::array<Monomial, C>& c) {
  std::array<std::array<int, B>, A> table{};
  for (size_t i = 0; i < A; ++i) {
    for (size_t j = 0; j < B; ++j) table[i][j] = index_of(c, {a[i].x + b[j].x, a[i].y + b[j].y, a[i].z + b[j].z});
  }
  return table;
}

constexpr auto kLinearTimesLinear = product_table(kLinearMonomials, kLinearMonomials, kQuadraticMonomials);
constexpr auto kQuadraticTimesLinear = product_table(kQuadraticMonomials, kLinearMonomials, kCubicMonomials);

using Linear = std::array<double, 4>;
using Quadratic = std::array<double, 10>;
using Cubic = std::array<double, 20>;

inline void add_product(const Linear& a, const Linear& b, double scale, Quadratic* out) {
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) (*out)[kLinearTimesLinear[i][j]] += scale * a[i] * b[j];
  }
}

inline void add_product(const Quadratic& a, const Linear& b, Cubic* out) {
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 4; ++j) (*out)[kQuadraticTimesLinear[i][j]] += a[i] * b[j];
  }
}

// An orthonormal basis of the null space of the 5x9 constraint matrix: the last four
// columns of Q in a Householder QR decomposition of its transpose. An orthonormal
// basis keeps the hidden-variable polynomial far better conditioned than one read off
// an elimination.
bool null_space(double A[9][5], std::array<std::array<double, 9>, 4>* basis) {
  // Reflector k is zero above row k; stored over all nine rows so that every loop below
  // has a fixed trip count.
  double v[5][9] = {};
  double beta[5];
  for (int k = 0; k < 5; ++k) {
    double norm2 = 0;
    for (int i = k; i < 9; ++i) norm2 += A[i][k] * A[i][k];
    if (!(norm2 > 1e-300)) return false;
    const double alpha = A[k][k] > 0 ? -std::sqrt(norm2) : std::sqrt(norm2);
    for (int i = k; i < 9; ++i) v[k][i] = A[i][k];
    v[k][k] -= alpha;
    double v_norm2 = 0;
    for (int i = 0; i < 9; ++i) v_norm2 += v[k][i] * v[k][i];
    beta[k] = 2.0 / v_norm2;
    // Reflect the remaining columns: A <- (I - beta v vᵀ) A.
    for (int j = k + 1; j < 5; ++j) {
      double d = 0;
      for (int i = 0; i < 9; ++i) d += v[k][i] * A[i][j];
      d *= beta[k];
      for (int i = 0; i < 9; ++i) A[i][j] -= d * v[k][i];
    }
  }
  // Q e_j = H_0 H_1 ... H_4 e_j for j = 5..8, the four columns at once.
  double q[9][4] = {};
  for (int f = 0; f < 4; ++f) q[5 + f][f] = 1;
  for (int k = 4; k >= 0; --k) {
    double d[4] = {};
    for (int i = 0; i < 9; ++i) {
      for (int f = 0; f < 4; ++f) d[f] += v[k][i] * q[i][f];
    }
    for (int f = 0; f < 4; ++f) d[f] *= beta[k];
    for (int i = 0; i < 9; ++i) {
      for (int f = 0; f < 4; ++f) q[i][f] -= d[f] * v[k][i];
    }
  }
  for (int f = 0; f < 4; ++f) {
    for (int i = 0; i < 9; ++i) (*basis)[f][i] = q[i][f];
  }
  return true;
}

// The ten cubic constraints det(E) = 0 and 2 E Eᵀ E - tr(E Eᵀ) E = 0.
void build_constraints(const std::array<std::array<double, 9>, 4>& basis, double A[10][20]) {
  Linear e[3][3];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 4; ++k) e[i][j][k] = basis[k][3 * i + j];
    }
  }
  // E Eᵀ (symmetric) and its trace.
  Quadratic eet[3][3];
  for (int i = 0; i < 3; ++i) {
    for (int j = i; j < 3; ++j) {
      eet[i][j].fill(0);
      for (int k = 0; k < 3; ++k) add_product(e[i][k], e[j][k], 1.0, &eet[i][j]);
      eet[j][i] = eet[i][j];
    }
  }
  Quadratic trace{};
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 10; ++k) trace[k] += eet[i][i][k];
  }
  // (2 E Eᵀ - tr I) E.
  Quadratic m[3][3];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 10; ++k) m[i][j][k] = 2 * eet[i][j][k] - (i == j ? trace[k] : 0.0);
    }
  }
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      Cubic c{};
      for (int k = 0; k < 3; ++k) add_product(m[i][k], e[k][j], &c);
      std::copy(c.begin(), c.end(), A[3 * i + j]);
    }
  }
  // det(E) by cofactors of the first row.
  Quadratic minor0{}, minor1{}, minor2{};
  add_product(e[1][1], e[2][2], 1.0, &minor0);
  add_product(e[1][2], e[2][1], -1.0, &minor0);
  add_product(e[1][2], e[2][0], 1.0, &minor1);
  add_product(e[1][0], e[2][2], -1.0, &minor1);
  add_product(e[1][0], e[2][1], 1.0, &minor2);
  add_product(e[1][1], e[2][0], -1.0, &minor2);
  Cubic det{};
  add_product(minor0, e[0][0], &det);
  add_product(minor1, e[0][1], &det);
  add_product(minor2, e[0][2], &det);
  std::copy(det.begin(), det.end(), A[9]);
}

// Forward elimination with partial pivoting on the first ten columns, then back
// substitution of rows 4..9 only: those are the ones the hidden-variable step needs.
bool eliminate(double A[10][20]) {
  for (int c = 0; c < 10; ++c) {
    int pivot = c;
    for (int r = c + 1; r < 10; ++r) {
      if (std::abs(A[r][c]) > std::abs(A[pivot][c])) pivot = r;
    }
    if (!(std::abs(A[pivot][c]) > 1e-300)) return false;
    // Whole rows, although columns left of c hold only eliminated (never read) values:
    // fixed trip counts vectorise, which beats skipping them.
    if (pivot != c) {
      for (int j = 0; j < 20; ++j) std::swap(A[c][j], A[pivot][j]);
    }
    const double inverse = 1.0 / A[c][c];
    for (int j = 0; j < 20; ++j) A[c][j] *= inverse;
    for (int r = c + 1; r < 10; ++r) {
      const double factor = A[r][c];
      for (int j = 0; j < 20; ++j) A[r][j] -= factor * A[c][j];
    }
  }
  for (int c = 9; c > 4; --c) {
    for (int r = 4; r < c; ++r) {
      const double factor = A[r][c];
      for (int j = 10; j < 20; ++j) A[r][j] -= factor * A[c][j];
      A[r][c] = 0;
    }
  }
  return true;
}

// Polynomials in z, ascending powers.
template <int N>
using Poly = std::array<double, N + 1>;

template <int N, int M>
Poly<N + M> multiply(const Poly<N>& a, const Poly<M>& b) {
  Poly<N + M> c{};
  for (int i = 0; i <= N; ++i) {
    for (int j = 0; j <= M; ++j) c[i + j] += a[i] * b[j];
  }
  return c;
}

template <int N>
Poly<N> subtract(const Poly<N>& a, const Poly<N>& b) {
  Poly<N> c;
  for (int i = 0; i <= N; ++i) c[i] = a[i] - b[i];
  return c;
}

struct HiddenRow {
  Poly<3> x, y;
  Poly<4> one;
};

// Row <upper> - z · row <lower>, where the two rows lead with m·z and m for the same
// monomial m: the leading terms cancel and what is left is linear in x and y with
// coefficients polynomial in z. Columns 10..19 hold xz², xz, x, yz², yz, y, z³, z², z, 1.
HiddenRow hidden_row(const double* upper, const double* lower) {
  HiddenRow row;
  row.x = {upper[12], upper[11] - lower[12], upper[10] - lower[11], -lower[10]};
  row.y = {upper[15], upper[14] - lower[15], upper[13] - lower[14], -lower[13]};
  row.one = {upper[19], upper[18] - lower[19], upper[17] - lower[18], upper[16] - lower[17], -lower[16]};
  return row;
}

template <int N>
double evaluate(const Poly<N>& p, double z) {
  double value = p[N];
  for (int i = N - 1; i >= 0; --i) value = value * z + p[i];
  return value;
}

}  // namespace

int essential_5pt(const std::array<Eigen::Vector3d, 5>& x1, const std::array<Eigen::Vector3d, 5>& x2,
                  std::array<Eigen::Matrix3d, 10>* essentials) {
  double Q[9][5];  // transposed: one correspondence per column
  for (int k = 0; k < 5; ++k) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) Q[3 * i + j][k] = x2[k][i] * x1[k][j];
    }
  }
  std::array<std::array<double, 9>, 4> basis;
  if (!null_space(Q, &basis)) return 0;

  double A[10][20];
  build_constraints(basis, A);
  if (!eliminate(A)) return 0;

  // Rows 4..9 lead with x²z, x², y²z, y², xyz, xy.
  const HiddenRow k = hidden_row(A[4], A[5]);
  const HiddenRow l = hidden_row(A[6], A[7]);
  const HiddenRow m = hidden_row(A[8], A[9]);
  // det [k; l; m] = 0 in z, degree 10.
  const Poly<7> minor_x = subtract<7>(multiply<3, 4>(l.y, m.one), multiply<4, 3>(l.one, m.y));
  const Poly<7> minor_y = subtract<7>(multiply<3, 4>(l.x, m.one), multiply<4, 3>(l.one, m.x));
  const Poly<6> minor_one = subtract<6>(multiply<3, 3>(l.x, m.y), multiply<3, 3>(l.y, m.x));
  const Poly<10> a = multiply<3, 7>(k.x, minor_x);
  const Poly<10> b = multiply<3, 7>(k.y, minor_y);
  const Poly<10> c = multiply<4, 6>(k.one, minor_one);
  Poly<10> det;
  for (int i = 0; i <= 10; ++i) det[i] = a[i] - b[i] + c[i];

  int degree = 10;
  const double scale = std::max({std::abs(det[10]), std::abs(det[9]), std::abs(det[0])});
  while (degree > 0 && std::abs(det[degree]) <= 1e-14 * scale) --degree;
  if (degree == 0) return 0;
  double roots[10];
  const int num_roots = real_roots_sturm(det.data(), degree, roots);

  int num_solutions = 0;
  for (int r = 0; r < num_roots; ++r) {
    const double z = roots[r];
    Eigen::Matrix3d B;
    const HiddenRow* rows[3] = {&k, &l, &m};
    for (int i = 0; i < 3; ++i) {
      B(i, 0) = evaluate<3>(rows[i]->x, z);
      B(i, 1) = evaluate<3>(rows[i]->y, z);
      B(i, 2) = evaluate<4>(rows[i]->one, z);
    }
    // (x, y, 1) spans the null space of B: the cross product of the two rows that give
    // the best-conditioned last component.
    Eigen::Vector3d best = B.row(0).cross(B.row(1));
    for (const Eigen::Vector3d& candidate : {Eigen::Vector3d(B.row(0).cross(B.row(2))), Eigen::Vector3d(B.row(1).cross(B.row(2)))}) {
      if (std::abs(candidate.z()) > std::abs(best.z())) best = candidate;
    }
    if (!(std::abs(best.z()) > 0)) continue;
    const double x = best.x() / best.z(), y = best.y() / best.z();
    Eigen::Matrix3d E;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        const int e = 3 * i + j;
        E(i, j) = x * basis[0][e] + y * basis[1][e] + z * basis[2][e] + basis[3][e];
      }
    }
    const double norm = E.norm();
    if (!(norm > 0) || !std::isfinite(norm)) continue;
    (*essentials)[num_solutions++] = E * (std::sqrt(2.0) / norm);
  }
  return num_solutions;
}

}  // namespace obscura
