#include "obscura/estimators/absolute_pose.h"

#include <cmath>

#include <Eigen/Eigenvalues>
#include <fmt/format.h>

#include "obscura/estimators/lo_ransac.h"
#include "obscura/estimators/match_order.h"
#include "obscura/estimators/pose_jacobians.h"
#include "obscura/estimators/pose_refinement.h"
#include "obscura/solvers/p3p.h"
#include "obscura/solvers/translation_2pt.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

// P3P samples over 2D-3D correspondences; residuals are (fx, fy)-scaled differences of
// undistorted normalised coordinates, i.e. pixels.
class AbsolutePoseProblem {
 public:
  using Model = PoseMatrix;
  struct Sample {
    int indices[3];
  };

  AbsolutePoseProblem(std::vector<Eigen::Vector2d> normalized, std::vector<Eigen::Vector3d> points, double fx, double fy,
                      double max_error, bool ordered, std::optional<Eigen::Matrix3d> known_rotation)
      : normalized_(std::move(normalized)),
        points_(std::move(points)),
        fx_(fx),
        fy_(fy),
        threshold2_(max_error * max_error),
        loss_(max_error),
        ordered_(ordered),
        known_rotation_(std::move(known_rotation)) {}

  int sample_size() const { return known_rotation_ ? kKnownRotationSampleSize : kP3PSampleSize; }
  int num_data() const { return static_cast<int>(points_.size()); }
  bool ordered_by_score() const { return ordered_; }

  bool draw_sample(RansacSampler& sampler, Sample* sample) {
    sampler.draw(num_data(), sample_size(), sample->indices);
    return true;
  }

  void generate(const Sample& sample, std::vector<Model>* models) const {
    if (known_rotation_) {
      const std::array<Eigen::Vector3d, 2> bearings = {normalized_[sample.indices[0]].homogeneous(),
                                                       normalized_[sample.indices[1]].homogeneous()};
      const std::array<Eigen::Vector3d, 2> points = {points_[sample.indices[0]], points_[sample.indices[1]]};
      Eigen::Vector3d t;
      if (translation_2pt(*known_rotation_, bearings, points, &t)) models->push_back(PoseMatrix(*known_rotation_, t));
      return;
    }
    std::array<Eigen::Vector3d, 3> bearings, points;
    for (int i = 0; i < 3; ++i) {
      bearings[i] = normalized_[sample.indices[i]].homogeneous().normalized();
      points[i] = points_[sample.indices[i]];
    }
    std::array<PoseMatrix, 4> poses;
    const int n = p3p(bearings, points, &poses);
    for (int i = 0; i < n; ++i) models->push_back(poses[i]);
  }

  // Squared pixel error, infinite behind the camera.
  double squared_error(const PoseMatrix& pose, int i) const {
    const Eigen::Vector3d X = pose.R * points_[i] + pose.t;
    if (!(X.z() > 0)) return std::numeric_limits<double>::infinity();
    const double inverse_z = 1.0 / X.z();
    const double dx = fx_ * (X.x() * inverse_z - normalized_[i].x());
    const double dy = fy_ * (X.y() * inverse_z - normalized_[i].y());
    return dx * dx + dy * dy;
  }

  RansacScore score(const PoseMatrix& pose, double bound) const {
    MsacScore score(threshold2_, bound);
    for (int i = 0; i < num_data(); ++i) {
      if (!score.add(squared_error(pose, i))) break;
    }
    return score.result();
  }

  std::vector<int> inliers(const PoseMatrix& pose) const {
    std::vector<int> result;
    for (int i = 0; i < num_data(); ++i) {
      if (squared_error(pose, i) < threshold2_) result.push_back(i);
    }
    return result;
  }

  PoseMatrix refine(const PoseMatrix& pose, int iterations) const {
    const std::vector<int> active = inliers(pose);
    if (static_cast<int>(active.size()) < 4) return pose;
    return refine_pose_levenberg_marquardt(pose, iterations, [&](const PoseMatrix& p, Matrix6d* JtJ, Vector6d* Jtr) {
      double cost = 0;
      for (const int i : active) {
        const Eigen::Vector3d RX = p.R * points_[i];
        const Eigen::Vector3d X = RX + p.t;
        if (!(X.z() > 0)) {
          cost += loss_.cost(threshold2_);
          continue;
        }
        const double inverse_z = 1.0 / X.z();
        const double u = X.x() * inverse_z, v = X.y() * inverse_z;
        const Eigen::Vector2d r(fx_ * (u - normalized_[i].x()), fy_ * (v - normalized_[i].y()));
        const double s = r.squaredNorm();
        cost += loss_.cost(s);
        if (!JtJ) continue;
        const Eigen::Matrix<double, 2, 6> J = pinhole_reprojection_jacobian(RX, X, fx_, fy_);
        const double w = loss_.weight(s);
        JtJ->selfadjointView<Eigen::Lower>().rankUpdate(J.transpose(), w);
        *Jtr += w * J.transpose() * r;
      }
      if (JtJ) *JtJ = JtJ->selfadjointView<Eigen::Lower>();
      return cost;
    });
  }

 private:
  std::vector<Eigen::Vector2d> normalized_;
  std::vector<Eigen::Vector3d> points_;
  double fx_, fy_, threshold2_;
  CauchyLoss loss_;
  bool ordered_;
  std::optional<Eigen::Matrix3d> known_rotation_;
};

PoseEstimate failure(std::string reason) {
  PoseEstimate estimate;
  estimate.failure_reason = std::move(reason);
  return estimate;
}

}  // namespace

void AbsolutePoseOptions::check() const {
  ransac.check();
  if (min_inliers < 3) fail("absolute pose min_inliers: expected >= 3, got {}", min_inliers);
  if (known_rotation && !(known_rotation->allFinite() &&
                          (known_rotation->transpose() * *known_rotation - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
                          known_rotation->determinant() > 0)) {
    fail("absolute pose known_rotation: expected a rotation matrix (R^T R = I, det R = 1)");
  }
}

PoseEstimate estimate_absolute_pose(const Camera& camera, const std::vector<Eigen::Vector2d>& points2D,
                                    const std::vector<Eigen::Vector3d>& points3D, const AbsolutePoseOptions& options,
                                    const std::vector<float>& scores) {
  options.check();
  camera.validate();
  if (points2D.size() != points3D.size()) {
    fail("absolute pose: points2D has {} entries but points3D has {}", points2D.size(), points3D.size());
  }
  if (!scores.empty() && scores.size() != points2D.size()) {
    fail("absolute pose: scores has {} entries, expected none or {} (one per correspondence)", scores.size(), points2D.size());
  }
  const int n = static_cast<int>(points2D.size());
  if (n < 3) return failure(fmt::format("too few matches: {} 2D-3D correspondences, P3P needs at least 3", n));
  for (int i = 0; i < n; ++i) {
    if (!points2D[i].allFinite() || !points3D[i].allFinite()) {
      return failure(fmt::format("invalid input: correspondence {} has a non-finite coordinate", i));
    }
  }
  // All 3D points on one line leave the rotation about it free.
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& X : points3D) mean += X;
  mean /= n;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& X : points3D) scatter += (X - mean) * (X - mean).transpose();
  const Eigen::Vector3d spread = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter, Eigen::EigenvaluesOnly).eigenvalues();
  if (!(spread[1] > 1e-12 * spread[2])) return failure("degenerate: the 3D points are collinear (or coincide)");

  const std::vector<int> order = order_by_score(n, scores);
  std::vector<Eigen::Vector2d> normalized;
  std::vector<Eigen::Vector3d> points;
  std::vector<int> original;  // index into the caller's arrays
  normalized.reserve(n);
  points.reserve(n);
  for (const int i : order) {
    const std::optional<Eigen::Vector2d> uv = camera.pixel_to_normalized(points2D[i]);
    if (!uv) continue;  // outside the lens model's valid range: cannot be an inlier
    normalized.push_back(*uv);
    points.push_back(points3D[i]);
    original.push_back(i);
  }
  if (normalized.size() < 3) return failure("too few matches: fewer than 3 points can be undistorted");

  AbsolutePoseProblem problem(std::move(normalized), std::move(points), camera.focal_x(), camera.focal_y(),
                              options.ransac.max_error, !scores.empty(), options.known_rotation);
  const RansacResult<PoseMatrix> ransac = run_lo_ransac(problem, options.ransac);
  PoseEstimate estimate;
  estimate.statistics = ransac.statistics;
  if (!ransac.success) {
    estimate.failure_reason = ransac.failure_reason;
    return estimate;
  }
  estimate.inliers.assign(1, std::vector<char>(n, 0));
  for (const int i : problem.inliers(ransac.model)) estimate.inliers[0][original[i]] = 1;
  estimate.num_inliers = ransac.statistics.num_inliers;
  estimate.cam_from_world = ransac.model.to_rigid();
  if (estimate.num_inliers < options.min_inliers) {
    estimate.failure_reason = fmt::format("too few inliers: {} (min_inliers = {})", estimate.num_inliers, options.min_inliers);
    return estimate;
  }
  estimate.success = true;
  return estimate;
}

}  // namespace obscura
