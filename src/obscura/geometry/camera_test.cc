#include "obscura/geometry/camera.h"

#include <gtest/gtest.h>

#include "obscura/util/error.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

std::vector<Camera> example_cameras() {
  return {
      Camera(CameraModel::kSimplePinhole, 640, 480, {500, 320, 240}),
      Camera(CameraModel::kPinhole, 1536, 1024, {1379.74, 1382.08, 760.595, 503.655}),
      Camera(CameraModel::kSimpleRadial, 1024, 768, {744.09, 512, 384, -0.029}),
      Camera(CameraModel::kRadial, 1024, 768, {744.09, 512, 384, -0.12, 0.03}),
      Camera(CameraModel::kOpenCV, 1600, 1200, {1200, 1190, 801, 599, -0.2, 0.05, 0.001, -0.0015}),
      Camera(CameraModel::kOpenCVFisheye, 1280, 1024, {700, 702, 640, 512, 0.05, -0.01, 0.002, -0.0005}),
      Camera(CameraModel::kFullOpenCV, 1600, 1200,
             {1200, 1190, 801, 599, -0.2, 0.05, 0.001, -0.0015, 0.01, 0.02, 0.001, 0.002}),
      Camera(CameraModel::kFov, 1280, 1024, {700, 700, 640, 512, 0.9}),
      Camera(CameraModel::kSimpleRadialFisheye, 1280, 1024, {700, 640, 512, 0.03}),
      Camera(CameraModel::kRadialFisheye, 1280, 1024, {700, 640, 512, 0.03, -0.005}),
      Camera(CameraModel::kThinPrismFisheye, 1280, 1024,
             {700, 702, 640, 512, 0.03, -0.005, 0.001, -0.001, 0.001, 0.0001, 0.0005, -0.0004}),
  };
}

TEST(Camera, EveryColmapModelByIdAndName) {
  for (int id = 0; id <= 10; ++id) {
    const std::optional<CameraModel> model = camera_model_from_id(id);
    ASSERT_TRUE(model) << id;
    EXPECT_EQ(camera_model_from_name(camera_model_name(*model)), *model);
  }
  EXPECT_FALSE(camera_model_from_id(11));
  EXPECT_EQ(camera_model_num_params(CameraModel::kThinPrismFisheye), 12);
  EXPECT_EQ(camera_model_num_params(CameraModel::kFov), 5);
}

TEST(Camera, OtherModelsProjectAsColmapDefinesThem) {
  const Eigen::Vector3d point(0.5, -0.25, 1);
  const double r = std::hypot(0.5, 0.25), theta = std::atan(r);
  // Fisheye without coefficients: the pixel's distance from the principal point is f * theta.
  const Camera fisheye(CameraModel::kOpenCVFisheye, 1000, 1000, {400, 410, 500, 505, 0, 0, 0, 0});
  EXPECT_TRUE(fisheye.project(point).isApprox(Eigen::Vector2d(500 + 400 * 0.5 * theta / r, 505 - 410 * 0.25 * theta / r)));
  const Camera radial(CameraModel::kRadialFisheye, 1000, 1000, {400, 500, 505, 0.1, 0.02});
  const double theta_d = theta * (1 + 0.1 * theta * theta + 0.02 * std::pow(theta, 4));
  EXPECT_TRUE(radial.project(point).isApprox(Eigen::Vector2d(500 + 400 * 0.5 * theta_d / r, 505 - 400 * 0.25 * theta_d / r)));
  // Thin prism: the sx1, sy1 terms shift by s * theta^2.
  const Camera prism(CameraModel::kThinPrismFisheye, 1000, 1000, {400, 410, 500, 505, 0, 0, 0, 0, 0, 0, 0.01, -0.02});
  const Eigen::Vector2d angle = Eigen::Vector2d(0.5, -0.25) * theta / r;
  EXPECT_TRUE(prism.project(point).isApprox(
      Eigen::Vector2d(500 + 400 * (angle.x() + 0.01 * theta * theta), 505 + 410 * (angle.y() - 0.02 * theta * theta))));
  // FOV: r_d = atan(2 r tan(omega / 2)) / omega.
  const Camera fov(CameraModel::kFov, 1000, 1000, {400, 410, 500, 505, 0.8});
  const double scale = std::atan(2 * r * std::tan(0.4)) / (0.8 * r);
  EXPECT_TRUE(fov.project(point).isApprox(Eigen::Vector2d(500 + 400 * 0.5 * scale, 505 - 410 * 0.25 * scale)));
  // FULL_OPENCV without its extra coefficients is OPENCV.
  const Camera opencv(CameraModel::kOpenCV, 1000, 1000, {400, 410, 500, 505, -0.1, 0.02, 0.001, 0.002});
  const Camera full(CameraModel::kFullOpenCV, 1000, 1000, {400, 410, 500, 505, -0.1, 0.02, 0.001, 0.002, 0, 0, 0, 0});
  EXPECT_TRUE(full.project(point).isApprox(opencv.project(point), 1e-14));
  const Camera rational(CameraModel::kFullOpenCV, 1000, 1000, {400, 410, 500, 505, -0.1, 0.02, 0.001, 0.002, 0, 0.5, 0, 0});
  EXPECT_FALSE(rational.project(point).isApprox(opencv.project(point), 1e-6));
  // A fisheye pixel of a ray at more than 90 degrees has no normalized point.
  EXPECT_FALSE(fisheye.pixel_to_normalized(Eigen::Vector2d(500 + 400 * 1.7, 505)));
}

TEST(Camera, ProjectUnprojectRoundTripsOverTheWholeImage) {
  Random random(1);
  for (const Camera& camera : example_cameras()) {
    for (int i = 0; i < 2000; ++i) {
      const Eigen::Vector2d pixel(random.uniform(0, camera.width), random.uniform(0, camera.height));
      const auto bearing = camera.unproject(pixel);
      ASSERT_TRUE(bearing.has_value()) << camera.to_string();
      EXPECT_NEAR(bearing->norm(), 1.0, 1e-12);
      const Eigen::Vector2d back = camera.project(*bearing);
      EXPECT_LT((back - pixel).norm(), 1e-6) << camera.to_string();
    }
  }
}

TEST(Camera, PrincipalPointFollowsColmapPixelConvention) {
  const Camera camera(CameraModel::kPinhole, 4, 2, {10, 10, 2, 1});
  // The optical axis hits the principal point; a pixel centre (col+0.5, row+0.5) is
  // 0.5 px from the image border.
  EXPECT_TRUE(camera.project(Eigen::Vector3d(0, 0, 1)).isApprox(Eigen::Vector2d(2, 1)));
  const Eigen::Vector3d top_left = *camera.unproject(Eigen::Vector2d(0.5, 0.5));
  EXPECT_NEAR(top_left.x() / top_left.z(), -0.15, 1e-12);
}

TEST(Camera, UndistortionReportsFailureInsteadOfAWrongAnswer) {
  // k1 < 0 folds the image: beyond the fold no undistorted point maps there.
  const Camera camera(CameraModel::kSimpleRadial, 1000, 1000, {100, 500, 500, -0.5});
  EXPECT_FALSE(camera.pixel_to_normalized(Eigen::Vector2d(5000, 5000)).has_value());
}

TEST(Camera, ParsesAndPrintsCameraLines) {
  const Camera camera = Camera::parse("SIMPLE_RADIAL 1024 768 744.08939501952079 512 384 -0.029090330852551395");
  EXPECT_EQ(camera.model, CameraModel::kSimpleRadial);
  EXPECT_EQ(camera.width, 1024);
  EXPECT_DOUBLE_EQ(camera.params[3], -0.029090330852551395);
  EXPECT_EQ(Camera::parse(camera.to_string()), camera);
}

TEST(Camera, RejectsMalformedCameraLinesWithReasons) {
  auto message = [](const std::string& text) {
    try {
      Camera::parse(text);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("FISHEYE 10 10 1 2 3").find("unknown camera model"), std::string::npos);
  EXPECT_NE(message("FOV 10 10 1 2 3 4").find("expected 5 parameters (fx, fy, cx, cy, omega)"), std::string::npos);
  EXPECT_NE(message("PINHOLE 10 10 1 2 3").find("expected 4 parameters"), std::string::npos);
  EXPECT_NE(message("PINHOLE 10 ten 1 2 3 4").find("WIDTH and HEIGHT"), std::string::npos);
  EXPECT_NE(message("PINHOLE 10 10 1 x 3 4").find("'x' is not a number"), std::string::npos);
  EXPECT_NE(message("PINHOLE 10 10 -1 1 3 4").find("focal length"), std::string::npos);
}

TEST(Camera, ScalingKeepsRaysOfCorrespondingPixels) {
  const Camera camera = example_cameras()[4];
  const Camera half = camera.scaled(0.5);
  const Eigen::Vector2d pixel(300.25, 911.5);
  EXPECT_TRUE(camera.unproject(pixel)->isApprox(*half.unproject(pixel * 0.5), 1e-9));
}

}  // namespace
}  // namespace obscura
