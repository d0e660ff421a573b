// Camera (COLMAP models and pixels) and Rigid3d (world-to-camera poses).

#include <pybind11/stl.h>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "bindings.h"
#include "conversions.h"
#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"

namespace obscura::python {

namespace {

Rigid3d rigid_from_qvec(const py::handle& qvec, const py::handle& tvec) {
  const Eigen::VectorXd q = float_vector(qvec, "qvec", 4);
  if (q.norm() < 1e-12) throw py::value_error("qvec: the quaternion (w, x, y, z) must not be zero");
  return Rigid3d(Eigen::Quaterniond(q(0), q(1), q(2), q(3)), float_vector(tvec, "tvec", 3));
}

py::array_t<double> qvec_of(const Rigid3d& pose) {
  Eigen::VectorXd q(4);
  q << pose.rotation.w(), pose.rotation.x(), pose.rotation.y(), pose.rotation.z();
  return to_array(q);
}

// (N, 3) points or one point of shape (3,), as the rows and whether the input was one point.
std::vector<Eigen::Vector3d> points_arg(const py::handle& value, const char* name, bool* single) {
  const py::array array = py::array::ensure(value);
  *single = array && array.ndim() == 1;
  if (*single) return {float_vector(value, name, 3)};
  return rows_of<3>(value, name);
}

std::vector<Eigen::Vector2d> pixels_arg(const py::handle& value, const char* name, bool* single) {
  const py::array array = py::array::ensure(value);
  *single = array && array.ndim() == 1;
  if (*single) return {float_vector(value, name, 2)};
  return rows_of<2>(value, name);
}

template <int D>
py::array_t<double> rows_or_single(const std::vector<Eigen::Matrix<double, D, 1>>& rows, bool single) {
  if (single) return to_array(Eigen::VectorXd(rows.front()));
  return to_array(rows);
}

}  // namespace

void bind_geometry(py::module_& m) {
  py::class_<Camera>(m, "Camera",
                     "Intrinsics of a COLMAP camera model (SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV) in\n"
                     "COLMAP's pixel convention: the centre of the top-left pixel is (0.5, 0.5).")
      .def(py::init([](const std::string& model, int width, int height, std::vector<double> params) {
             Camera camera(camera_model_from_name(model), width, height, std::move(params));
             camera.validate();
             return camera;
           }),
           py::arg("model"), py::arg("width"), py::arg("height"), py::arg("params"),
           "Camera(model, width, height, params): model by COLMAP name, params in COLMAP's order.")
      .def_static("from_colmap", &Camera::parse, py::arg("text"),
                  "Parses \"MODEL WIDTH HEIGHT PARAMS...\" (a cameras.txt line without the id), e.g.\n"
                  "Camera.from_colmap(\"PINHOLE 1536 1024 1381.2 1381.2 768 512\").")
      .def("to_colmap", &Camera::to_string, "\"MODEL WIDTH HEIGHT PARAMS...\", the inverse of from_colmap.")
      .def_property_readonly("model", [](const Camera& c) { return std::string(camera_model_name(c.model)); },
                             "COLMAP model name.")
      .def_readonly("width", &Camera::width, "Image width in pixels.")
      .def_readonly("height", &Camera::height, "Image height in pixels.")
      .def_readonly("params", &Camera::params, "Parameters in COLMAP's order for the model.")
      .def_property_readonly("param_names", [](const Camera& c) { return std::string(camera_model_param_names(c.model)); },
                             "The parameters' names, e.g. \"fx, fy, cx, cy\".")
      .def_property_readonly("focal_x", &Camera::focal_x, "Focal length along x in pixels.")
      .def_property_readonly("focal_y", &Camera::focal_y, "Focal length along y in pixels.")
      .def_property_readonly("principal_x", &Camera::principal_x, "Principal point x (COLMAP pixels).")
      .def_property_readonly("principal_y", &Camera::principal_y, "Principal point y (COLMAP pixels).")
      .def_property_readonly("has_distortion", &Camera::has_distortion, "Whether the model has non-zero distortion.")
      .def(
          "project",
          [](const Camera& camera, const py::handle& points) {
            bool single = false;
            std::vector<Eigen::Vector3d> in = points_arg(points, "points", &single);
            std::vector<Eigen::Vector2d> out(in.size());
            for (size_t i = 0; i < in.size(); ++i) out[i] = camera.project(in[i]);
            return rows_or_single(out, single);
          },
          py::arg("points"),
          "Pixels of points in camera coordinates (z > 0): (N, 3) -> (N, 2), or (3,) -> (2,).")
      .def(
          "unproject",
          [](const Camera& camera, const py::handle& pixels) {
            bool single = false;
            std::vector<Eigen::Vector2d> in = pixels_arg(pixels, "pixels", &single);
            std::vector<Eigen::Vector3d> out(in.size());
            for (size_t i = 0; i < in.size(); ++i) {
              out[i] = camera.unproject(in[i]).value_or(Eigen::Vector3d::Constant(std::nan("")));
            }
            return rows_or_single(out, single);
          },
          py::arg("pixels"),
          "Unit bearing vectors in camera coordinates of pixels: (N, 2) -> (N, 3), or (2,) -> (3,). Rows where\n"
          "undistortion does not converge are NaN.")
      .def("scaled", &Camera::scaled, py::arg("factor"), "The same camera for an image scaled by `factor`.")
      .def("__eq__", [](const Camera& a, const Camera& b) { return a == b; })
      .def("__repr__", [](const Camera& c) { return "Camera.from_colmap(\"" + c.to_string() + "\")"; });

  py::class_<Rigid3d>(m, "Rigid3d",
                      "A rigid transform x' = R x + t; camera poses are world-to-camera (cam_from_world), as in\n"
                      "COLMAP and hloc. The quaternion qvec is (w, x, y, z).")
      .def(py::init<>(), "The identity.")
      .def(py::init(&rigid_from_qvec), py::arg("qvec"), py::arg("tvec"),
           "Rigid3d(qvec, tvec): quaternion (w, x, y, z), normalized, and translation.")
      .def_static(
          "from_matrix",
          [](const py::handle& R, const py::handle& t) {
            return Rigid3d(Eigen::Matrix3d(float_square(R, "R", 3)), Eigen::Vector3d(float_vector(t, "t", 3)));
          },
          py::arg("R"), py::arg("t"), "From a 3x3 rotation matrix and a translation.")
      .def_static(
          "from_center",
          [](const py::handle& R, const py::handle& center) {
            return Rigid3d::from_center(float_square(R, "R", 3), float_vector(center, "center", 3));
          },
          py::arg("R"), py::arg("center"),
          "The world-to-camera pose of a camera with world-to-camera rotation R at `center` (world).")
      .def_property_readonly("qvec", &qvec_of, "Rotation quaternion (w, x, y, z).")
      .def_property_readonly("tvec", [](const Rigid3d& p) { return to_array(Eigen::VectorXd(p.translation)); },
                             "Translation t.")
      .def_property_readonly("R", [](const Rigid3d& p) { return to_array(Eigen::MatrixXd(p.rotation_matrix())); },
                             "3x3 rotation matrix.")
      .def("matrix", [](const Rigid3d& p) { return to_array(Eigen::MatrixXd(p.matrix())); }, "The 3x4 matrix [R | t].")
      .def("center", [](const Rigid3d& p) { return to_array(Eigen::VectorXd(p.center())); },
           "For a world-to-camera pose: the camera centre in world coordinates (-R^T t).")
      .def("inverse", &Rigid3d::inverse, "The inverse transform.")
      .def(
          "__mul__", [](const Rigid3d& a, const Rigid3d& b) { return a * b; }, py::is_operator(),
          "Composition: (a * b) * x == a * (b * x).")
      .def(
          "transform",
          [](const Rigid3d& pose, const py::handle& points) {
            bool single = false;
            std::vector<Eigen::Vector3d> in = points_arg(points, "points", &single);
            for (Eigen::Vector3d& x : in) x = pose * x;
            return rows_or_single(in, single);
          },
          py::arg("points"), "R x + t for points (N, 3) or one point (3,).")
      .def("__repr__", [](const Rigid3d& p) {
        return fmt::format("Rigid3d(qvec=[{:.9g}, {:.9g}, {:.9g}, {:.9g}], tvec=[{:.9g}, {:.9g}, {:.9g}])", p.rotation.w(),
                           p.rotation.x(), p.rotation.y(), p.rotation.z(), p.translation.x(), p.translation.y(),
                           p.translation.z());
      });

  m.def("rotation_distance_deg", &rotation_distance_deg, py::arg("a"), py::arg("b"),
        "Angle in degrees of the rotation R_a R_b^T (0 .. 180).");
  m.def("center_distance", &center_distance, py::arg("a"), py::arg("b"),
        "Distance between the camera centres of two world-to-camera poses.");
}

}  // namespace obscura::python
