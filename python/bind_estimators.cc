// LO-RANSAC estimators with their options and statistics (absolute, relative and
// semi-generalized relative pose). The estimation runs without the GIL.

#include <string>

#include <pybind11/stl.h>

#include <fmt/format.h>

#include "bindings.h"
#include "conversions.h"
#include "obscura/estimators/absolute_pose.h"
#include "obscura/estimators/relative_pose.h"
#include "obscura/estimators/semi_generalized_pose.h"

namespace obscura::python {

namespace {

// The estimator's own RANSAC defaults when the caller passes None.
RansacOptions ransac_or(const std::optional<RansacOptions>& given, const RansacOptions& fallback) {
  return given ? *given : fallback;
}

ReferenceView make_reference_view(const Rigid3d& cam_from_world, const Camera& camera, const py::handle& query_points,
                                  const py::handle& reference_points, const py::handle& scores) {
  ReferenceView view{cam_from_world, camera, rows_of<2>(query_points, "query_points"),
                     rows_of<2>(reference_points, "reference_points"), float_list(scores, "scores")};
  if (view.query_points.size() != view.reference_points.size()) {
    throw py::value_error(fmt::format("query_points has {} rows but reference_points has {}", view.query_points.size(),
                                      view.reference_points.size()));
  }
  return view;
}

}  // namespace

void bind_estimators(py::module_& m) {
  const RansacOptions d;
  py::class_<RansacOptions>(m, "RansacOptions", "Settings shared by every LO-RANSAC estimator.")
      .def(py::init([](double max_error, double confidence, int min_iterations, int max_iterations, uint64_t seed,
                       bool use_prosac, int prosac_iterations, int lo_rounds, int lo_iterations, int final_iterations) {
             RansacOptions o;
             o.max_error = max_error;
             o.confidence = confidence;
             o.min_iterations = min_iterations;
             o.max_iterations = max_iterations;
             o.seed = seed;
             o.use_prosac = use_prosac;
             o.prosac_iterations = prosac_iterations;
             o.lo_rounds = lo_rounds;
             o.lo_iterations = lo_iterations;
             o.final_iterations = final_iterations;
             o.check();
             return o;
           }),
           py::kw_only(), py::arg("max_error") = d.max_error, py::arg("confidence") = d.confidence,
           py::arg("min_iterations") = d.min_iterations, py::arg("max_iterations") = d.max_iterations,
           py::arg("seed") = d.seed, py::arg("use_prosac") = d.use_prosac,
           py::arg("prosac_iterations") = d.prosac_iterations, py::arg("lo_rounds") = d.lo_rounds,
           py::arg("lo_iterations") = d.lo_iterations, py::arg("final_iterations") = d.final_iterations,
           "Keyword arguments set the fields; the values are checked (obscura.Error names the field).")
      .def_readwrite("max_error", &RansacOptions::max_error,
                     "Inlier threshold in pixels (reprojection error for absolute pose, Sampson error otherwise).")
      .def_readwrite("confidence", &RansacOptions::confidence, "Stop once a better model would have been found with "
                                                               "this probability.")
      .def_readwrite("min_iterations", &RansacOptions::min_iterations, "Samples drawn before the adaptive stop.")
      .def_readwrite("max_iterations", &RansacOptions::max_iterations, "Most samples drawn.")
      .def_readwrite("seed", &RansacOptions::seed, "Seed of the sampler.")
      .def_readwrite("use_prosac", &RansacOptions::use_prosac, "Draw early samples from the best-scored matches.")
      .def_readwrite("prosac_iterations", &RansacOptions::prosac_iterations,
                     "Samples after which PROSAC draws from all matches.")
      .def_readwrite("lo_rounds", &RansacOptions::lo_rounds, "Local optimisation rounds per new best model.")
      .def_readwrite("lo_iterations", &RansacOptions::lo_iterations, "Levenberg-Marquardt iterations per round.")
      .def_readwrite("final_iterations", &RansacOptions::final_iterations,
                     "Levenberg-Marquardt iterations of the final refinement.")
      .def("check", &RansacOptions::check, "Raises obscura.Error naming the first field out of range.")
      .def("__repr__", [](const RansacOptions& o) {
        return fmt::format("RansacOptions(max_error={}, confidence={}, min_iterations={}, max_iterations={}, seed={}, "
                           "use_prosac={}, prosac_iterations={}, lo_rounds={}, lo_iterations={}, final_iterations={})",
                           o.max_error, o.confidence, o.min_iterations, o.max_iterations, o.seed,
                           o.use_prosac ? "True" : "False", o.prosac_iterations, o.lo_rounds, o.lo_iterations,
                           o.final_iterations);
      });

  py::class_<RansacStatistics>(m, "RansacStatistics", "What one LO-RANSAC run did.")
      .def_readonly("iterations", &RansacStatistics::iterations, "Minimal samples drawn.")
      .def_readonly("num_models", &RansacStatistics::num_models, "Candidate models scored.")
      .def_readonly("local_optimizations", &RansacStatistics::local_optimizations,
                    "Times a new best model was locally optimised.")
      .def_readonly("num_inliers", &RansacStatistics::num_inliers, "Inliers of the result.")
      .def_readonly("inlier_ratio", &RansacStatistics::inlier_ratio, "Inliers over correspondences.")
      .def_readonly("cost", &RansacStatistics::cost, "MSAC cost of the result.")
      .def_readonly("used_prosac", &RansacStatistics::used_prosac, "Whether PROSAC ordered the samples.")
      .def("__repr__", [](const RansacStatistics& s) {
        return fmt::format("RansacStatistics(iterations={}, num_models={}, local_optimizations={}, num_inliers={}, "
                           "inlier_ratio={:.4g}, cost={:.6g}, used_prosac={})",
                           s.iterations, s.num_models, s.local_optimizations, s.num_inliers, s.inlier_ratio, s.cost,
                           s.used_prosac ? "True" : "False");
      });

  py::class_<PoseEstimate>(m, "PoseEstimate",
                           "The result of estimate_absolute_pose / estimate_semi_generalized_pose. On failure only\n"
                           "failure_reason (and the statistics there are) is meaningful.")
      .def_readonly("success", &PoseEstimate::success)
      .def_readonly("failure_reason", &PoseEstimate::failure_reason, "Why it failed (\"too few matches: ...\", ...).")
      .def_readonly("cam_from_world", &PoseEstimate::cam_from_world, "The query's world-to-camera pose.")
      .def_readonly("num_inliers", &PoseEstimate::num_inliers)
      .def_property_readonly(
          "inliers",
          [](const PoseEstimate& e) {
            std::vector<py::array_t<bool>> masks;
            for (const std::vector<char>& mask : e.inliers) masks.push_back(mask_to_array(mask));
            return masks;
          },
          "Boolean inlier masks: one per reference view (semi-generalized), a single one (absolute).")
      .def_readonly("statistics", &PoseEstimate::statistics)
      .def("__bool__", [](const PoseEstimate& e) { return e.success; })
      .def("__repr__", [](const PoseEstimate& e) {
        return e.success ? fmt::format("PoseEstimate(success=True, num_inliers={})", e.num_inliers)
                         : fmt::format("PoseEstimate(success=False, failure_reason='{}')", e.failure_reason);
      });

  py::class_<RelativePoseEstimate>(m, "RelativePoseEstimate", "The result of estimate_relative_pose.")
      .def_readonly("success", &RelativePoseEstimate::success)
      .def_readonly("failure_reason", &RelativePoseEstimate::failure_reason)
      .def_readonly("cam2_from_cam1", &RelativePoseEstimate::cam2_from_cam1,
                    "x2 ~ R x1 + t in camera coordinates, |t| = 1.")
      .def_readonly("num_inliers", &RelativePoseEstimate::num_inliers)
      .def_property_readonly("inliers", [](const RelativePoseEstimate& e) { return mask_to_array(e.inliers); },
                             "Boolean inlier mask, one entry per match.")
      .def_property_readonly(
          "inlier_parallax_deg",
          [](const RelativePoseEstimate& e) {
            return py::array_t<double>(static_cast<py::ssize_t>(e.inlier_parallax_deg.size()),
                                       e.inlier_parallax_deg.data());
          },
          "Per inlier, the angle in degrees between its two viewing rays.")
      .def_readonly("statistics", &RelativePoseEstimate::statistics)
      .def("__bool__", [](const RelativePoseEstimate& e) { return e.success; })
      .def("__repr__", [](const RelativePoseEstimate& e) {
        return e.success ? fmt::format("RelativePoseEstimate(success=True, num_inliers={})", e.num_inliers)
                         : fmt::format("RelativePoseEstimate(success=False, failure_reason='{}')", e.failure_reason);
      });

  py::class_<ReferenceView>(m, "ReferenceView", "One posed reference image and its matches with the query.")
      .def(py::init(&make_reference_view), py::arg("cam_from_world"), py::arg("camera"), py::arg("query_points"),
           py::arg("reference_points"), py::arg("scores") = py::none(),
           "ReferenceView(cam_from_world, camera, query_points (N, 2), reference_points (N, 2), scores=None):\n"
           "matching pixels (COLMAP convention) in the query and the reference; scores order PROSAC sampling.")
      .def_readonly("cam_from_world", &ReferenceView::cam_from_world)
      .def_readonly("camera", &ReferenceView::camera)
      .def_property_readonly("query_points", [](const ReferenceView& v) { return to_array(v.query_points); })
      .def_property_readonly("reference_points", [](const ReferenceView& v) { return to_array(v.reference_points); })
      .def("__len__", [](const ReferenceView& v) { return v.query_points.size(); });

  m.def(
      "estimate_absolute_pose",
      [](const Camera& camera, const py::handle& points2D, const py::handle& points3D,
         const std::optional<RansacOptions>& ransac, int min_inliers, const py::handle& scores) {
        const std::vector<Eigen::Vector2d> x = rows_of<2>(points2D, "points2D");
        const std::vector<Eigen::Vector3d> X = rows_of<3>(points3D, "points3D");
        const std::vector<float> s = float_list(scores, "scores");
        AbsolutePoseOptions options;
        options.ransac = ransac_or(ransac, options.ransac);
        options.min_inliers = min_inliers;
        py::gil_scoped_release release;
        return estimate_absolute_pose(camera, x, X, options, s);
      },
      py::arg("camera"), py::arg("points2D"), py::arg("points3D"), py::kw_only(), py::arg("ransac") = py::none(),
      py::arg("min_inliers") = AbsolutePoseOptions().min_inliers, py::arg("scores") = py::none(),
      "Camera pose from 2D-3D correspondences: P3P (Lambda Twist) in LO-RANSAC, MSAC on reprojection error\n"
      "(pixels), refined by Levenberg-Marquardt. points2D: (N, 2) pixels (COLMAP convention); points3D: (N, 3);\n"
      "ransac: RansacOptions (None: max_error 8 px and the other defaults); scores: optional (N,) match\n"
      "confidences for PROSAC. Returns a PoseEstimate; degenerate data give success=False with a reason.");

  m.def(
      "estimate_relative_pose",
      [](const Camera& camera1, const py::handle& points1, const Camera& camera2, const py::handle& points2,
         const std::optional<RansacOptions>& ransac, int min_inliers, const py::handle& scores) {
        const std::vector<Eigen::Vector2d> x1 = rows_of<2>(points1, "points1");
        const std::vector<Eigen::Vector2d> x2 = rows_of<2>(points2, "points2");
        const std::vector<float> s = float_list(scores, "scores");
        RelativePoseOptions options;
        options.ransac = ransac_or(ransac, options.ransac);
        options.min_inliers = min_inliers;
        py::gil_scoped_release release;
        return estimate_relative_pose(camera1, x1, camera2, x2, options, s);
      },
      py::arg("camera1"), py::arg("points1"), py::arg("camera2"), py::arg("points2"), py::kw_only(),
      py::arg("ransac") = py::none(), py::arg("min_inliers") = RelativePoseOptions().min_inliers,
      py::arg("scores") = py::none(),
      "Two-view relative pose with known intrinsics: five-point samples in LO-RANSAC, scored by Sampson\n"
      "error in pixels. points1, points2: (N, 2) matching pixels; ransac None: max_error 2 px. Returns a\n"
      "RelativePoseEstimate with cam2_from_cam1 (|t| = 1).");

  m.def(
      "estimate_semi_generalized_pose",
      [](const Camera& query_camera, const std::vector<ReferenceView>& views,
         const std::optional<RansacOptions>& ransac, int min_inliers, const std::string& scale) {
        SemiGeneralizedPoseOptions options;
        options.ransac = ransac_or(ransac, options.ransac);
        options.min_inliers = min_inliers;
        options.scale = parse_query_scale(scale, "scale");
        py::gil_scoped_release release;
        return estimate_semi_generalized_pose(query_camera, views, options);
      },
      py::arg("query_camera"), py::arg("views"), py::kw_only(), py::arg("ransac") = py::none(),
      py::arg("min_inliers") = SemiGeneralizedPoseOptions().min_inliers,
      py::arg("scale") = query_scale_name(SemiGeneralizedPoseOptions().scale),
      "Query pose from matches with several posed reference images and no 3D points: five matches with\n"
      "one reference in LO-RANSAC, the scale by the consensus of the other references' matches\n"
      "(scale=\"consensus\") or by a sixth sampled match (\"sampled\", E5+1 as in the paper); Sampson\n"
      "error in pixels over all pairs. views: list of ReferenceView; ransac None: max_error 4 px.\n"
      "Returns a PoseEstimate with one inlier mask per view.");
}

}  // namespace obscura::python
