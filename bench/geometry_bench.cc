// Minimal solvers and LO-RANSAC estimators on synthetic data. Each benchmark cycles
// through pre-generated random instances so that no timing includes data generation.
// BM_OpenCV* run OpenCV's solvers on the same instances: a baseline measured in the same
// process, since absolute figures depend on the machine.
#include <benchmark/benchmark.h>

#include <vector>

#include <opencv2/calib3d.hpp>

#include "obscura/estimators/absolute_pose.h"
#include "obscura/estimators/relative_pose.h"
#include "obscura/estimators/semi_generalized_pose.h"
#include "obscura/geometry/synthetic.h"
#include "obscura/localization/pose_uncertainty.h"
#include "obscura/solvers/e5p1.h"
#include "obscura/solvers/essential_5pt.h"
#include "obscura/solvers/essential_decomposition.h"
#include "obscura/solvers/p3p.h"
#include "obscura/util/random.h"

namespace obscura {
namespace {

constexpr int kInstances = 1024;

Eigen::Vector3d random_point_in_view(Random& random) {
  return Eigen::Vector3d(random.uniform(-1, 1), random.uniform(-1, 1), 1) * random.uniform(1, 10);
}

struct RelativeInstance {
  std::array<Eigen::Vector3d, 5> x1, x2;
};

std::vector<RelativeInstance> relative_instances() {
  Random random(1);
  std::vector<RelativeInstance> instances(kInstances);
  for (RelativeInstance& instance : instances) {
    const PoseMatrix pose(random_rotation(random, 60), random_unit_vector(random));
    for (int i = 0; i < 5;) {
      const Eigen::Vector3d X = random_point_in_view(random);
      if ((pose * X).z() < 0.1) continue;
      instance.x1[i] = X.normalized();
      instance.x2[i] = (pose * X).normalized();
      ++i;
    }
  }
  return instances;
}

void BM_Essential5pt(benchmark::State& state) {
  const std::vector<RelativeInstance> instances = relative_instances();
  std::array<Eigen::Matrix3d, 10> essentials;
  size_t k = 0;
  for (auto _ : state) {
    const RelativeInstance& instance = instances[k++ % kInstances];
    benchmark::DoNotOptimize(essential_5pt(instance.x1, instance.x2, &essentials));
  }
}
BENCHMARK(BM_Essential5pt);

// The 5-point relative pose as PoseLib's relpose_5pt counts it: E matrices decomposed
// into the poses that pass cheirality.
void BM_RelativePose5pt(benchmark::State& state) {
  const std::vector<RelativeInstance> instances = relative_instances();
  std::array<Eigen::Matrix3d, 10> essentials;
  std::array<PoseMatrix, 4> poses;
  size_t k = 0;
  for (auto _ : state) {
    const RelativeInstance& instance = instances[k++ % kInstances];
    const int n = essential_5pt(instance.x1, instance.x2, &essentials);
    int total = 0;
    for (int i = 0; i < n; ++i) total += relative_poses_from_essential(essentials[i], instance.x1.data(), instance.x2.data(), 5, &poses);
    benchmark::DoNotOptimize(total);
  }
}
BENCHMARK(BM_RelativePose5pt);

// cv::findEssentialMat on exactly five points runs its five-point kernel once (no RANSAC
// loop) and returns every solution stacked; image points are the bearings in normalised
// coordinates (K = I).
void BM_OpenCV_Essential5pt(benchmark::State& state) {
  const std::vector<RelativeInstance> instances = relative_instances();
  std::vector<std::array<cv::Point2d, 5>> p1(kInstances), p2(kInstances);
  for (int k = 0; k < kInstances; ++k) {
    for (int i = 0; i < 5; ++i) {
      const Eigen::Vector3d& a = instances[k].x1[i];
      const Eigen::Vector3d& b = instances[k].x2[i];
      p1[k][i] = cv::Point2d(a.x() / a.z(), a.y() / a.z());
      p2[k][i] = cv::Point2d(b.x() / b.z(), b.y() / b.z());
    }
  }
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  size_t k = 0, solutions = 0;
  for (auto _ : state) {
    const size_t i = k++ % kInstances;
    const cv::Mat E = cv::findEssentialMat(cv::Mat(5, 1, CV_64FC2, p1[i].data()), cv::Mat(5, 1, CV_64FC2, p2[i].data()), K,
                                           cv::RANSAC, 0.999, 1e-3);
    solutions += E.rows / 3;
    benchmark::DoNotOptimize(E.data);
  }
  state.counters["solutions"] = benchmark::Counter(static_cast<double>(solutions) / k);
}
BENCHMARK(BM_OpenCV_Essential5pt);

void BM_E5p1(benchmark::State& state) {
  Random random(2);
  std::vector<E5p1Sample> samples(kInstances);
  for (E5p1Sample& sample : samples) {
    auto camera = [&]() { return look_at(random_unit_vector(random) * random.uniform(4, 8), Eigen::Vector3d::Zero(), random_unit_vector(random)); };
    const PoseMatrix query = camera();
    sample.a_from_world = camera();
    sample.b_from_world = camera();
    auto visible = [&](const PoseMatrix& other) {
      while (true) {
        const Eigen::Vector3d X(random.uniform(-1.5, 1.5), random.uniform(-1.5, 1.5), random.uniform(-1.5, 1.5));
        if ((query * X).z() > 0.5 && (other * X).z() > 0.5) return X;
      }
    };
    for (int i = 0; i < 5; ++i) {
      const Eigen::Vector3d X = visible(sample.a_from_world);
      sample.query_a[i] = query * X;
      sample.reference_a[i] = sample.a_from_world * X;
    }
    const Eigen::Vector3d X = visible(sample.b_from_world);
    sample.query_b = query * X;
    sample.reference_b = sample.b_from_world * X;
  }
  std::array<PoseMatrix, 10> poses;
  size_t k = 0;
  for (auto _ : state) benchmark::DoNotOptimize(e5p1(samples[k++ % kInstances], &poses));
}
BENCHMARK(BM_E5p1);

struct AbsoluteInstance {
  std::array<Eigen::Vector3d, 3> bearings, points;
};

std::vector<AbsoluteInstance> absolute_instances() {
  Random random(3);
  std::vector<AbsoluteInstance> instances(kInstances);
  for (AbsoluteInstance& instance : instances) {
    const PoseMatrix world_from_camera = PoseMatrix(random_rotation(random), Eigen::Vector3d(random.normal(), random.normal(), random.normal())).inverse();
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d X = random_point_in_view(random);
      instance.bearings[i] = X.normalized();
      instance.points[i] = world_from_camera * X;
    }
  }
  return instances;
}

void BM_P3P(benchmark::State& state) {
  const std::vector<AbsoluteInstance> instances = absolute_instances();
  std::array<PoseMatrix, 4> poses;
  size_t k = 0;
  for (auto _ : state) {
    const AbsoluteInstance& instance = instances[k++ % kInstances];
    benchmark::DoNotOptimize(p3p(instance.bearings, instance.points, &poses));
  }
}
BENCHMARK(BM_P3P);

// cv::solveP3P on the same instances, normalised image points (K = I, no distortion);
// state.range(0) is the method: SOLVEPNP_P3P (Gao et al.) or SOLVEPNP_AP3P (Ke and
// Roumeliotis).
void BM_OpenCV_P3P(benchmark::State& state) {
  const std::vector<AbsoluteInstance> instances = absolute_instances();
  std::vector<std::array<cv::Point3d, 3>> object(kInstances);
  std::vector<std::array<cv::Point2d, 3>> image(kInstances);
  for (int k = 0; k < kInstances; ++k) {
    for (int i = 0; i < 3; ++i) {
      const Eigen::Vector3d& X = instances[k].points[i];
      const Eigen::Vector3d& y = instances[k].bearings[i];
      object[k][i] = cv::Point3d(X.x(), X.y(), X.z());
      image[k][i] = cv::Point2d(y.x() / y.z(), y.y() / y.z());
    }
  }
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  const int method = static_cast<int>(state.range(0));
  std::vector<cv::Mat> rvecs, tvecs;
  size_t k = 0, solutions = 0;
  for (auto _ : state) {
    const size_t i = k++ % kInstances;
    solutions += cv::solveP3P(cv::Mat(3, 1, CV_64FC3, object[i].data()), cv::Mat(3, 1, CV_64FC2, image[i].data()), K,
                              cv::noArray(), rvecs, tvecs, method);
    benchmark::DoNotOptimize(rvecs.data());
  }
  state.counters["solutions"] = benchmark::Counter(static_cast<double>(solutions) / k);
}
BENCHMARK(BM_OpenCV_P3P)->Arg(cv::SOLVEPNP_P3P)->Arg(cv::SOLVEPNP_AP3P);

// A camera at ~11 m from a 10 x 4 x 4 m box of points, 1000 x 800 px, f = 800.
const Camera kCamera(CameraModel::kPinhole, 1000, 800, {800, 800, 500, 400});

PoseMatrix random_view(Random& random) {
  return look_at(Eigen::Vector3d(random.uniform(-6, 6), random.uniform(-14, -8), random.uniform(-1.5, 1.5)),
                 Eigen::Vector3d(random.uniform(-1, 1), 0, random.uniform(-0.5, 0.5)));
}

bool project(const PoseMatrix& pose, const Eigen::Vector3d& X, Eigen::Vector2d* pixel) {
  const Eigen::Vector3d Xc = pose * X;
  if (Xc.z() < 0.5) return false;
  *pixel = kCamera.project(Xc);
  return pixel->x() >= 0 && pixel->y() >= 0 && pixel->x() < kCamera.width && pixel->y() < kCamera.height;
}

// 1000 2D-3D correspondences, 1 px noise, 50 % outliers.
void BM_P3PRansac(benchmark::State& state) {
  Random random(4);
  const PoseMatrix query = random_view(random);
  std::vector<Eigen::Vector2d> points2D;
  std::vector<Eigen::Vector3d> points3D;
  while (points2D.size() < 1000) {
    const Eigen::Vector3d X(random.uniform(-5, 5), random.uniform(-2, 2), random.uniform(-2, 2));
    Eigen::Vector2d pixel;
    if (!project(query, X, &pixel)) continue;
    if (random.uniform() < 0.5) pixel = Eigen::Vector2d(random.uniform(0, 1000), random.uniform(0, 800));
    points2D.push_back(pixel + Eigen::Vector2d(random.normal(), random.normal()));
    points3D.push_back(X);
  }
  AbsolutePoseOptions options;
  for (auto _ : state) {
    ++options.ransac.seed;
    const PoseEstimate estimate = estimate_absolute_pose(kCamera, points2D, points3D, options);
    if (!estimate.success) state.SkipWithError("estimation failed");
    benchmark::DoNotOptimize(estimate.cam_from_world);
  }
}
BENCHMARK(BM_P3PRansac)->Unit(benchmark::kMillisecond);

// The covariance of a pose from 300 points, each triangulated from three references
// (pose_uncertainty.h): what every answered pose adds to the P3P LO-RANSAC above.
void BM_PoseUncertainty(benchmark::State& state) {
  Random random(5);
  const PoseMatrix query_matrix = random_view(random);
  std::vector<Rigid3d> reference_poses;
  for (int r = 0; r < 3; ++r) {
    const PoseMatrix view = random_view(random);
    reference_poses.emplace_back(view.R, view.t);
  }
  std::vector<PosedReference> references;
  for (const Rigid3d& pose : reference_poses) references.push_back({&kCamera, pose});
  std::vector<QueryPoint3D> points;
  while (points.size() < 300) {
    const Eigen::Vector3d X(random.uniform(-5, 5), random.uniform(-2, 2), random.uniform(-2, 2));
    QueryPoint3D point;
    point.point = X;
    bool seen = project(query_matrix, X, &point.query_point);
    for (int r = 0; r < 3 && seen; ++r) {
      Eigen::Vector2d pixel;
      const PoseMatrix view(reference_poses[r].rotation_matrix(), reference_poses[r].translation);
      seen = project(view, X, &pixel);
      point.references.push_back(r);
      point.reference_points.push_back(pixel + Eigen::Vector2d(random.normal(), random.normal()));
    }
    if (!seen) continue;
    point.query_point += Eigen::Vector2d(random.normal(), random.normal());
    points.push_back(point);
  }
  const Rigid3d query(query_matrix.R, query_matrix.t);
  for (auto _ : state) {
    const std::optional<PoseUncertainty> uncertainty = pose_uncertainty(kCamera, query, points, references, 4.0);
    if (!uncertainty) state.SkipWithError("no uncertainty");
    benchmark::DoNotOptimize(uncertainty->covariance);
  }
}
BENCHMARK(BM_PoseUncertainty)->Unit(benchmark::kMillisecond);

// One query-reference pair, 1000 matches, 1 px noise, 50 % outliers: what re-ranking
// verifies per retrieved reference (with the re-ranking's 1000-iteration cap).
void BM_RelativePoseRansac(benchmark::State& state) {
  Random random(6);
  const PoseMatrix camera1 = random_view(random), camera2 = random_view(random);
  std::vector<Eigen::Vector2d> points1, points2;
  while (points1.size() < 1000) {
    const Eigen::Vector3d X(random.uniform(-5, 5), random.uniform(-2, 2), random.uniform(-2, 2));
    Eigen::Vector2d p1, p2;
    if (!project(camera1, X, &p1) || !project(camera2, X, &p2)) continue;
    if (random.uniform() < 0.5) {
      p1 = Eigen::Vector2d(random.uniform(0, 1000), random.uniform(0, 800));
      p2 = Eigen::Vector2d(random.uniform(0, 1000), random.uniform(0, 800));
    }
    points1.push_back(p1 + Eigen::Vector2d(random.normal(), random.normal()));
    points2.push_back(p2 + Eigen::Vector2d(random.normal(), random.normal()));
  }
  RelativePoseOptions options;
  options.ransac.max_iterations = 1000;
  for (auto _ : state) {
    ++options.ransac.seed;
    const RelativePoseEstimate estimate = estimate_relative_pose(kCamera, points1, kCamera, points2, options);
    if (!estimate.success) state.SkipWithError("estimation failed");
    benchmark::DoNotOptimize(estimate.cam2_from_cam1);
  }
}
BENCHMARK(BM_RelativePoseRansac)->Unit(benchmark::kMillisecond);

// 10 references x 100 matches, 1 px noise, 50 % outliers (/0), or 20 % outliers with the
// first reference and 90 % with the nine others (/1, one reference sharing the scene);
// E5+1's sixth match sampled or the scale by consensus (semi_generalized_pose.h). The
// counter is the mean number of samples drawn before the stopping rule ended RANSAC.
void BM_E5p1Ransac(benchmark::State& state, QueryScale scale) {
  const bool one_good_reference = state.range(0) == 1;
  Random random(5);
  const PoseMatrix query = random_view(random);
  std::vector<ReferenceView> views;
  for (int v = 0; v < 10; ++v) {
    const double outliers = one_good_reference ? (v == 0 ? 0.2 : 0.9) : 0.5;
    const PoseMatrix reference = random_view(random);
    ReferenceView view;
    view.cam_from_world = reference.to_rigid();
    view.camera = kCamera;
    while (view.query_points.size() < 100) {
      const Eigen::Vector3d X(random.uniform(-5, 5), random.uniform(-2, 2), random.uniform(-2, 2));
      Eigen::Vector2d q, r;
      if (!project(query, X, &q) || !project(reference, X, &r)) continue;
      if (random.uniform() < outliers) {
        q = Eigen::Vector2d(random.uniform(0, 1000), random.uniform(0, 800));
        r = Eigen::Vector2d(random.uniform(0, 1000), random.uniform(0, 800));
      }
      view.query_points.push_back(q + Eigen::Vector2d(random.normal(), random.normal()));
      view.reference_points.push_back(r + Eigen::Vector2d(random.normal(), random.normal()));
    }
    views.push_back(std::move(view));
  }
  SemiGeneralizedPoseOptions options;
  options.scale = scale;
  double iterations = 0;
  for (auto _ : state) {
    ++options.ransac.seed;
    const PoseEstimate estimate = estimate_semi_generalized_pose(kCamera, views, options);
    if (!estimate.success) state.SkipWithError("estimation failed");
    iterations += estimate.statistics.iterations;
    benchmark::DoNotOptimize(estimate.cam_from_world);
  }
  state.counters["samples"] = benchmark::Counter(iterations, benchmark::Counter::kAvgIterations);
}
BENCHMARK_CAPTURE(BM_E5p1Ransac, sampled, QueryScale::kSampled)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_E5p1Ransac, consensus, QueryScale::kConsensus)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace obscura
