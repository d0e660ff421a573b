// Minimal solvers: every solution, as PoseLib's Python API returns them.

#include <pybind11/stl.h>

#include <fmt/format.h>

#include "bindings.h"
#include "conversions.h"
#include "obscura/solvers/e5p1.h"
#include "obscura/solvers/essential_5pt.h"
#include "obscura/solvers/essential_decomposition.h"
#include "obscura/solvers/p3p.h"

namespace obscura::python {

namespace {

template <size_t N>
std::vector<Rigid3d> rigid_poses(const std::array<PoseMatrix, N>& poses, int count) {
  std::vector<Rigid3d> out;
  out.reserve(count);
  for (int i = 0; i < count; ++i) out.push_back(poses[i].to_rigid());
  return out;
}

// p3p's precondition, checked so that a caller's (x, y, 1) rows fail loudly.
void check_unit_rows(const std::array<Eigen::Vector3d, 3>& rows, const char* name) {
  for (size_t i = 0; i < rows.size(); ++i) {
    if (std::abs(rows[i].norm() - 1.0) > 1e-6) {
      throw py::value_error(fmt::format("{}: row {} has length {:.6g}; bearings must be unit vectors", name, i,
                                        rows[i].norm()));
    }
  }
}

}  // namespace

void bind_solvers(py::module_& m) {
  m.def(
      "p3p",
      [](const py::handle& bearings, const py::handle& points) {
        const auto x = fixed_rows_of<3, 3>(bearings, "bearings");
        const auto X = fixed_rows_of<3, 3>(points, "points");
        check_unit_rows(x, "bearings");
        std::array<PoseMatrix, 4> poses;
        return rigid_poses(poses, p3p(x, X, &poses));
      },
      py::arg("bearings"), py::arg("points"),
      "Perspective-three-point (Lambda Twist): every world-to-camera pose (list of Rigid3d, 0 to 4) with\n"
      "bearings[i] ~ R points[i] + t at positive depth. bearings: (3, 3) unit vectors; points: (3, 3) world points.");

  m.def(
      "essential_5pt",
      [](const py::handle& x1, const py::handle& x2) {
        const auto a = fixed_rows_of<5, 3>(x1, "x1");
        const auto b = fixed_rows_of<5, 3>(x2, "x2");
        std::array<Eigen::Matrix3d, 10> essentials;
        const int n = essential_5pt(a, b, &essentials);
        std::vector<py::array_t<double>> out;
        for (int i = 0; i < n; ++i) out.push_back(to_array(Eigen::MatrixXd(essentials[i])));
        return out;
      },
      py::arg("x1"), py::arg("x2"),
      "Five-point relative pose (Nister): every essential matrix E (list of (3, 3) arrays, up to 10) with\n"
      "x2^T E x1 = 0 for five bearing correspondences x1, x2 of shape (5, 3) (any positive scale), where\n"
      "x2 ~ R x1 + t and E = [t]x R.");

  m.def(
      "relative_poses_from_essential",
      [](const py::handle& E, const py::handle& x1, const py::handle& x2) {
        const Eigen::Matrix3d essential = float_square(E, "E", 3);
        const std::vector<Eigen::Vector3d> a = rows_of<3>(x1, "x1");
        const std::vector<Eigen::Vector3d> b = rows_of<3>(x2, "x2");
        if (a.size() != b.size()) {
          throw py::value_error(fmt::format("x1 has {} rows but x2 has {}", a.size(), b.size()));
        }
        std::array<PoseMatrix, 4> poses;
        return rigid_poses(poses, relative_poses_from_essential(essential, a.data(), b.data(),
                                                                static_cast<int>(a.size()), &poses));
      },
      py::arg("E"), py::arg("x1"), py::arg("x2"),
      "The relative poses cam2_from_cam1 (|t| = 1) of essential matrix E that put every correspondence of\n"
      "x1, x2 ((N, 3) bearings) in front of both cameras (list of Rigid3d, 0 to 4).");

  m.def(
      "e5p1",
      [](const py::handle& query_a, const py::handle& reference_a, const py::handle& query_b,
         const py::handle& reference_b, const Rigid3d& a_from_world, const Rigid3d& b_from_world) {
        E5p1Sample sample;
        sample.query_a = fixed_rows_of<5, 3>(query_a, "query_a");
        sample.reference_a = fixed_rows_of<5, 3>(reference_a, "reference_a");
        sample.query_b = float_vector(query_b, "query_b", 3);
        sample.reference_b = float_vector(reference_b, "reference_b", 3);
        sample.a_from_world = PoseMatrix(a_from_world);
        sample.b_from_world = PoseMatrix(b_from_world);
        std::array<PoseMatrix, 10> poses;
        return rigid_poses(poses, e5p1(sample, &poses));
      },
      py::arg("query_a"), py::arg("reference_a"), py::arg("query_b"), py::arg("reference_b"), py::arg("a_from_world"),
      py::arg("b_from_world"),
      "E5+1 semi-generalized relative pose: every query world-to-camera pose (list of Rigid3d, up to 10) from\n"
      "five query bearings matched to reference A (query_a, reference_a: (5, 3)), one more matched to\n"
      "reference B (query_b, reference_b: (3,)) and the references' known poses a_from_world, b_from_world.\n"
      "Bearings may have any positive scale.");
}

}  // namespace obscura::python
