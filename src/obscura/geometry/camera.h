#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

namespace obscura {

// Every COLMAP camera model, with COLMAP's ids, names, parameter order and distortion
// functions (the fisheye models distort the angle from the optical axis).
enum class CameraModel : int {
  kSimplePinhole = 0,        // f, cx, cy
  kPinhole = 1,              // fx, fy, cx, cy
  kSimpleRadial = 2,         // f, cx, cy, k
  kRadial = 3,               // f, cx, cy, k1, k2
  kOpenCV = 4,               // fx, fy, cx, cy, k1, k2, p1, p2
  kOpenCVFisheye = 5,        // fx, fy, cx, cy, k1, k2, k3, k4
  kFullOpenCV = 6,           // fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6
  kFov = 7,                  // fx, fy, cx, cy, omega
  kSimpleRadialFisheye = 8,  // f, cx, cy, k
  kRadialFisheye = 9,        // f, cx, cy, k1, k2
  kThinPrismFisheye = 10,    // fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, sx1, sy1
};

std::string_view camera_model_name(CameraModel model);
// Throws naming the accepted models when `name` is none of them.
CameraModel camera_model_from_name(std::string_view name);
std::optional<CameraModel> camera_model_from_id(int id);
int camera_model_num_params(CameraModel model);
// "f, cx, cy, k" and so on, for help texts and error messages.
std::string_view camera_model_param_names(CameraModel model);

// Intrinsics in COLMAP's pixel convention: the centre of the top-left pixel is at
// (0.5, 0.5), so a pixel (col, row) of an OpenCV image has coordinates (col+0.5, row+0.5).
struct Camera {
  CameraModel model = CameraModel::kPinhole;
  int width = 0;
  int height = 0;
  std::vector<double> params;

  Camera() = default;
  Camera(CameraModel model, int width, int height, std::vector<double> params);

  // Parses "MODEL WIDTH HEIGHT PARAMS..." (the cameras.txt line without the id).
  static Camera parse(std::string_view text);
  std::string to_string() const;

  double focal_x() const;
  double focal_y() const;
  double mean_focal() const { return 0.5 * (focal_x() + focal_y()); }
  double principal_x() const;
  double principal_y() const;
  bool has_distortion() const;

  // Camera coordinates (z > 0 expected) to pixel coordinates.
  Eigen::Vector2d project(const Eigen::Vector3d& point_in_camera) const;
  // Normalised image coordinates (x/z, y/z) to pixels, and back. The inverse undoes the
  // distortion iteratively and returns nothing when it does not converge (far outside
  // the field of view of a strongly distorted lens).
  Eigen::Vector2d normalized_to_pixel(const Eigen::Vector2d& normalized) const;
  std::optional<Eigen::Vector2d> pixel_to_normalized(const Eigen::Vector2d& pixel) const;
  // Unit bearing vector in camera coordinates for a pixel.
  std::optional<Eigen::Vector3d> unproject(const Eigen::Vector2d& pixel) const;

  // The same camera for an image scaled by `factor` (both axes).
  Camera scaled(double factor) const;

  // Throws naming the problem when the parameter count or values are not usable.
  void validate() const;

  bool operator==(const Camera& other) const = default;

 private:
  // pixel_to_normalized for the models without the analytic radial-tangential Jacobian.
  std::optional<Eigen::Vector2d> undistort_other(const Eigen::Vector2d& distorted) const;
};

}  // namespace obscura
