#include "obscura/geometry/camera.h"

#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Geometry>  // homogeneous(), which Eigen/Core only declares

#include "obscura/util/error.h"

namespace obscura {
namespace {

struct ModelInfo {
  CameraModel model;
  std::string_view name;
  int num_params;
  std::string_view param_names;
};

constexpr std::array<ModelInfo, 11> kModels = {{
    {CameraModel::kSimplePinhole, "SIMPLE_PINHOLE", 3, "f, cx, cy"},
    {CameraModel::kPinhole, "PINHOLE", 4, "fx, fy, cx, cy"},
    {CameraModel::kSimpleRadial, "SIMPLE_RADIAL", 4, "f, cx, cy, k"},
    {CameraModel::kRadial, "RADIAL", 5, "f, cx, cy, k1, k2"},
    {CameraModel::kOpenCV, "OPENCV", 8, "fx, fy, cx, cy, k1, k2, p1, p2"},
    {CameraModel::kOpenCVFisheye, "OPENCV_FISHEYE", 8, "fx, fy, cx, cy, k1, k2, k3, k4"},
    {CameraModel::kFullOpenCV, "FULL_OPENCV", 12, "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6"},
    {CameraModel::kFov, "FOV", 5, "fx, fy, cx, cy, omega"},
    {CameraModel::kSimpleRadialFisheye, "SIMPLE_RADIAL_FISHEYE", 4, "f, cx, cy, k"},
    {CameraModel::kRadialFisheye, "RADIAL_FISHEYE", 5, "f, cx, cy, k1, k2"},
    {CameraModel::kThinPrismFisheye, "THIN_PRISM_FISHEYE", 12, "fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, sx1, sy1"},
}};

// Models with one focal length (f, cx, cy, ...); the others have fx, fy, cx, cy.
bool single_focal(CameraModel model) {
  return model == CameraModel::kSimplePinhole || model == CameraModel::kSimpleRadial ||
         model == CameraModel::kRadial || model == CameraModel::kSimpleRadialFisheye ||
         model == CameraModel::kRadialFisheye;
}

// Models whose distortion distort() (radial-tangential with an analytic Jacobian) covers.
bool polynomial_model(CameraModel model) { return static_cast<int>(model) <= static_cast<int>(CameraModel::kOpenCV); }

// The angle-based fisheye models: the normalized point (u, v) = tan(theta) * direction is
// mapped to theta * direction before the model's polynomial in theta.
Eigen::Vector2d fisheye_angle_point(const Eigen::Vector2d& uv) {
  const double r = uv.norm();
  if (!(r > std::numeric_limits<double>::epsilon())) return uv;
  return uv * (std::atan(r) / r);
}

// Distorted normalized coordinates of the models polynomial_model() leaves out; `extra`
// are the parameters after the focal lengths and principal point.
Eigen::Vector2d distort_other(CameraModel model, const double* extra, const Eigen::Vector2d& uv) {
  switch (model) {
    case CameraModel::kFullOpenCV: {
      const double u = uv.x(), v = uv.y(), r2 = uv.squaredNorm(), r4 = r2 * r2, r6 = r4 * r2;
      const double radial = (1 + extra[0] * r2 + extra[1] * r4 + extra[4] * r6) /
                            (1 + extra[5] * r2 + extra[6] * r4 + extra[7] * r6);
      return {u * radial + 2 * extra[2] * u * v + extra[3] * (r2 + 2 * u * u),
              v * radial + 2 * extra[3] * u * v + extra[2] * (r2 + 2 * v * v)};
    }
    case CameraModel::kFov: {
      // Devernay and Faugeras' field-of-view model: r_d = atan(2 r tan(omega/2)) / omega.
      const double omega = extra[0], r = uv.norm();
      if (std::abs(omega) < 1e-8) return uv;
      if (r < 1e-12) return uv * (2 * std::tan(omega / 2) / omega);
      return uv * (std::atan(2 * r * std::tan(omega / 2)) / (r * omega));
    }
    case CameraModel::kOpenCVFisheye:
    case CameraModel::kSimpleRadialFisheye:
    case CameraModel::kRadialFisheye: {
      const Eigen::Vector2d angle = fisheye_angle_point(uv);
      const double t2 = angle.squaredNorm();
      double k[4] = {extra[0], 0, 0, 0};
      if (model != CameraModel::kSimpleRadialFisheye) k[1] = extra[1];
      if (model == CameraModel::kOpenCVFisheye) k[2] = extra[2], k[3] = extra[3];
      return angle * (1 + t2 * (k[0] + t2 * (k[1] + t2 * (k[2] + t2 * k[3]))));
    }
    case CameraModel::kThinPrismFisheye: {
      const Eigen::Vector2d angle = fisheye_angle_point(uv);
      const double u = angle.x(), v = angle.y(), r2 = angle.squaredNorm();
      const double radial = r2 * (extra[0] + r2 * (extra[1] + r2 * (extra[4] + r2 * extra[5])));
      return {u + u * radial + 2 * extra[2] * u * v + extra[3] * (r2 + 2 * u * u) + extra[6] * r2,
              v + v * radial + 2 * extra[3] * u * v + extra[2] * (r2 + 2 * v * v) + extra[7] * r2};
    }
    default: return uv;
  }
}

const ModelInfo& info(CameraModel model) { return kModels[static_cast<int>(model)]; }

struct Distortion {
  double k1 = 0, k2 = 0, p1 = 0, p2 = 0;
};

Distortion distortion_of(const Camera& camera) {
  const std::vector<double>& p = camera.params;
  switch (camera.model) {
    case CameraModel::kSimpleRadial: return {p[3], 0, 0, 0};
    case CameraModel::kRadial: return {p[3], p[4], 0, 0};
    case CameraModel::kOpenCV: return {p[4], p[5], p[6], p[7]};
    default: return {};
  }
}

// Distorted normalised coordinates and their Jacobian with respect to the undistorted ones.
Eigen::Vector2d distort(const Distortion& d, const Eigen::Vector2d& uv, Eigen::Matrix2d* jacobian) {
  const double u = uv.x(), v = uv.y();
  const double u2 = u * u, v2 = v * v, uv_ = u * v, r2 = u2 + v2;
  const double radial = d.k1 * r2 + d.k2 * r2 * r2;
  const Eigen::Vector2d delta(u * radial + 2 * d.p1 * uv_ + d.p2 * (r2 + 2 * u2),
                              v * radial + 2 * d.p2 * uv_ + d.p1 * (r2 + 2 * v2));
  if (jacobian) {
    const double dradial = d.k1 + 2 * d.k2 * r2;  // d(radial)/d(r2)
    (*jacobian)(0, 0) = 1 + radial + u * dradial * 2 * u + 2 * d.p1 * v + d.p2 * 6 * u;
    (*jacobian)(0, 1) = u * dradial * 2 * v + 2 * d.p1 * u + d.p2 * 2 * v;
    (*jacobian)(1, 0) = v * dradial * 2 * u + 2 * d.p2 * v + d.p1 * 2 * u;
    (*jacobian)(1, 1) = 1 + radial + v * dradial * 2 * v + 2 * d.p2 * u + d.p1 * 6 * v;
  }
  return uv + delta;
}

}  // namespace

std::string_view camera_model_name(CameraModel model) { return info(model).name; }

CameraModel camera_model_from_name(std::string_view name) {
  for (const ModelInfo& model : kModels) {
    if (model.name == name) return model.model;
  }
  fail("unknown camera model '{}' (expected one of COLMAP's: SIMPLE_PINHOLE, PINHOLE, SIMPLE_RADIAL, RADIAL, OPENCV, "
       "OPENCV_FISHEYE, FULL_OPENCV, FOV, SIMPLE_RADIAL_FISHEYE, RADIAL_FISHEYE, THIN_PRISM_FISHEYE)",
       name);
}

std::optional<CameraModel> camera_model_from_id(int id) {
  if (id < 0 || id >= static_cast<int>(kModels.size())) return std::nullopt;
  return kModels[id].model;
}

int camera_model_num_params(CameraModel model) { return info(model).num_params; }
std::string_view camera_model_param_names(CameraModel model) { return info(model).param_names; }

Camera::Camera(CameraModel model_, int width_, int height_, std::vector<double> params_)
    : model(model_), width(width_), height(height_), params(std::move(params_)) {}

Camera Camera::parse(std::string_view text) {
  std::istringstream in{std::string(text)};
  std::string name;
  Camera camera;
  if (!(in >> name)) fail("camera: expected 'MODEL WIDTH HEIGHT PARAMS...', got '{}'", text);
  camera.model = camera_model_from_name(name);
  if (!(in >> camera.width >> camera.height)) {
    fail("camera '{}': expected integer WIDTH and HEIGHT after the model name", text);
  }
  std::string token;
  while (in >> token) {
    try {
      size_t used = 0;
      camera.params.push_back(std::stod(token, &used));
      if (used != token.size()) throw std::invalid_argument(token);
    } catch (const std::exception&) {
      fail("camera '{}': parameter '{}' is not a number", text, token);
    }
  }
  camera.validate();
  return camera;
}

std::string Camera::to_string() const {
  std::string text = fmt::format("{} {} {}", camera_model_name(model), width, height);
  for (double p : params) text += fmt::format(" {:.17g}", p);
  return text;
}

void Camera::validate() const {
  const int expected = camera_model_num_params(model);
  if (static_cast<int>(params.size()) != expected) {
    fail("camera {}: expected {} parameters ({}), got {}", camera_model_name(model), expected,
         camera_model_param_names(model), params.size());
  }
  if (width <= 0 || height <= 0) fail("camera {}: width and height must be positive, got {}x{}", camera_model_name(model), width, height);
  for (double p : params) {
    if (!std::isfinite(p)) fail("camera {}: parameters must be finite", camera_model_name(model));
  }
  if (!(focal_x() > 0) || !(focal_y() > 0)) fail("camera {}: focal length must be positive", camera_model_name(model));
}

double Camera::focal_x() const { return params[0]; }
double Camera::focal_y() const { return single_focal(model) ? params[0] : params[1]; }
double Camera::principal_x() const { return single_focal(model) ? params[1] : params[2]; }
double Camera::principal_y() const { return single_focal(model) ? params[2] : params[3]; }

bool Camera::has_distortion() const {
  const size_t first_extra = single_focal(model) ? 3 : 4;
  for (size_t i = first_extra; i < params.size(); ++i) {
    if (params[i] != 0) return true;
  }
  // The fisheye models distort the angle even without coefficients.
  return model == CameraModel::kOpenCVFisheye || model == CameraModel::kSimpleRadialFisheye ||
         model == CameraModel::kRadialFisheye || model == CameraModel::kThinPrismFisheye;
}

Eigen::Vector2d Camera::normalized_to_pixel(const Eigen::Vector2d& normalized) const {
  const double* extra = params.data() + (single_focal(model) ? 3 : 4);
  const Eigen::Vector2d distorted = polynomial_model(model) ? distort(distortion_of(*this), normalized, nullptr)
                                                             : distort_other(model, extra, normalized);
  return {focal_x() * distorted.x() + principal_x(), focal_y() * distorted.y() + principal_y()};
}

Eigen::Vector2d Camera::project(const Eigen::Vector3d& point_in_camera) const {
  return normalized_to_pixel(point_in_camera.head<2>() / point_in_camera.z());
}

std::optional<Eigen::Vector2d> Camera::pixel_to_normalized(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d distorted((pixel.x() - principal_x()) / focal_x(), (pixel.y() - principal_y()) / focal_y());
  if (!has_distortion()) return distorted;
  if (!polynomial_model(model)) return undistort_other(distorted);
  // Newton's method on distort(uv) = distorted, started at the distorted point.
  // A root beyond the fold of the lens model (where distortion stops being monotonic)
  // is not the point that was imaged, so such roots count as failure.
  const Distortion d = distortion_of(*this);
  auto valid = [&](const Eigen::Vector2d& uv, const Eigen::Matrix2d& jacobian) {
    const double r2 = uv.squaredNorm();
    return jacobian.determinant() > 0 && 1 + d.k1 * r2 + d.k2 * r2 * r2 > 0;
  };
  Eigen::Vector2d uv = distorted;
  constexpr int kMaxIterations = 100;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    Eigen::Matrix2d jacobian;
    const Eigen::Vector2d residual = distort(d, uv, &jacobian) - distorted;
    if (residual.squaredNorm() < 1e-26) return valid(uv, jacobian) ? std::optional(uv) : std::nullopt;
    if (!(std::abs(jacobian.determinant()) > 1e-12)) return std::nullopt;
    uv -= jacobian.inverse() * residual;
    if (!uv.allFinite()) return std::nullopt;
  }
  return std::nullopt;
}

std::optional<Eigen::Vector2d> Camera::undistort_other(const Eigen::Vector2d& distorted) const {
  // Newton's method with a central-difference Jacobian, in the angle-point space for the
  // fisheye models, where their distortion is a polynomial (so a ray at 90 degrees or
  // beyond, which has no normalized point, is a failure rather than a huge one).
  const double* extra = params.data() + (single_focal(model) ? 3 : 4);
  const bool fisheye = model != CameraModel::kFullOpenCV && model != CameraModel::kFov;
  // From the angle point back to the normalized point.
  const auto lift = [&](const Eigen::Vector2d& point) -> std::optional<Eigen::Vector2d> {
    if (!fisheye) return point;
    const double theta = point.norm();
    if (!(theta < M_PI / 2)) return std::nullopt;
    return theta > std::numeric_limits<double>::epsilon() ? point * (std::tan(theta) / theta) : point;
  };
  const auto forward = [&](const Eigen::Vector2d& point) -> std::optional<Eigen::Vector2d> {
    const std::optional<Eigen::Vector2d> normalized = lift(point);
    if (!normalized) return std::nullopt;
    return distort_other(model, extra, *normalized);
  };
  Eigen::Vector2d point = distorted;
  constexpr int kMaxIterations = 100;
  constexpr double kStep = 1e-7;
  for (int iteration = 0; iteration < kMaxIterations; ++iteration) {
    const std::optional<Eigen::Vector2d> at = forward(point);
    if (!at) return std::nullopt;
    const Eigen::Vector2d residual = *at - distorted;
    Eigen::Matrix2d jacobian;
    for (int axis = 0; axis < 2; ++axis) {
      const Eigen::Vector2d step = Eigen::Vector2d::Unit(axis) * kStep;
      const auto plus = forward(point + step), minus = forward(point - step);
      if (!plus || !minus) return std::nullopt;
      jacobian.col(axis) = (*plus - *minus) / (2 * kStep);
    }
    if (residual.squaredNorm() < 1e-24) {
      if (!(jacobian.determinant() > 0)) return std::nullopt;  // beyond the lens model's fold
      return lift(point);
    }
    if (!(std::abs(jacobian.determinant()) > 1e-12)) return std::nullopt;
    point -= jacobian.inverse() * residual;
    if (!point.allFinite()) return std::nullopt;
  }
  return std::nullopt;
}

std::optional<Eigen::Vector3d> Camera::unproject(const Eigen::Vector2d& pixel) const {
  const std::optional<Eigen::Vector2d> normalized = pixel_to_normalized(pixel);
  if (!normalized) return std::nullopt;
  return normalized->homogeneous().normalized();
}

Camera Camera::scaled(double factor) const {
  Camera result = *this;
  result.width = static_cast<int>(std::lround(width * factor));
  result.height = static_cast<int>(std::lround(height * factor));
  const int num_scaled = single_focal(model) ? 3 : 4;  // focal(s) and principal point
  for (int i = 0; i < num_scaled; ++i) result.params[i] *= factor;
  return result;
}

}  // namespace obscura
