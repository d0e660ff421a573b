#include "obscura/estimators/relative_pose.h"

#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include <fmt/format.h>

#include "obscura/estimators/lo_ransac.h"
#include "obscura/estimators/match_order.h"
#include "obscura/estimators/pose_refinement.h"
#include "obscura/estimators/sampson_error.h"
#include "obscura/geometry/pose_matrix.h"
#include "obscura/geometry/skew.h"
#include "obscura/solvers/essential_5pt.h"
#include "obscura/solvers/essential_decomposition.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

class RelativePoseProblem {
 public:
  using Model = PoseMatrix;  // cam2_from_cam1
  using Sample = std::array<int, 5>;

  RelativePoseProblem(std::vector<Eigen::Vector3d> x1, std::vector<Eigen::Vector3d> x2, SampsonWeights weights,
                      double max_error, bool ordered)
      : x1_(std::move(x1)),
        x2_(std::move(x2)),
        weights_(weights),
        threshold2_(max_error * max_error),
        loss_(max_error),
        ordered_(ordered) {}

  int sample_size() const { return 5; }
  int num_data() const { return static_cast<int>(x1_.size()); }
  bool ordered_by_score() const { return ordered_; }

  bool draw_sample(RansacSampler& sampler, Sample* sample) {
    sampler.draw(num_data(), 5, sample->data());
    return true;
  }

  void generate(const Sample& sample, std::vector<Model>* models) const {
    std::array<Eigen::Vector3d, 5> x1, x2;
    for (int i = 0; i < 5; ++i) {
      x1[i] = x1_[sample[i]];
      x2[i] = x2_[sample[i]];
    }
    std::array<Eigen::Matrix3d, 10> essentials;
    const int num_essentials = essential_5pt(x1, x2, &essentials);
    for (int e = 0; e < num_essentials; ++e) {
      std::array<PoseMatrix, 4> poses;
      const int n = relative_poses_from_essential(essentials[e], x1.data(), x2.data(), 5, &poses);
      for (int i = 0; i < n; ++i) models->push_back(poses[i]);
    }
  }

  static Eigen::Matrix3d essential(const PoseMatrix& pose) { return skew(pose.t) * pose.R; }

  RansacScore score(const PoseMatrix& pose, double bound) const {
    MsacScore score(threshold2_, bound);
    const Eigen::Matrix3d E = essential(pose);
    for (size_t i = 0; i < x1_.size(); ++i) {
      if (!score.add(squared_sampson(E, weights_, x1_[i], x2_[i]))) break;
    }
    return score.result();
  }

  std::vector<char> inlier_mask(const PoseMatrix& pose) const {
    const Eigen::Matrix3d E = essential(pose);
    std::vector<char> mask(x1_.size(), 0);
    for (size_t i = 0; i < x1_.size(); ++i) mask[i] = squared_sampson(E, weights_, x1_[i], x2_[i]) < threshold2_;
    return mask;
  }

  PoseMatrix refine(const PoseMatrix& pose, int iterations) const {
    const std::vector<char> mask = inlier_mask(pose);
    int num_active = 0;
    for (char m : mask) num_active += m;
    if (num_active < 5) return pose;
    PoseMatrix refined = refine_pose_levenberg_marquardt(pose, iterations, [&](const PoseMatrix& p, Matrix6d* JtJ, Vector6d* Jtr) {
      const Eigen::Matrix3d E = essential(p);
      // dE/d(ω, δt) for R <- exp([ω]×) R, t <- t + δt: [t]× [e_k]× R and [e_k]× R. The
      // length of t is not observable; the damping keeps steps out of that direction.
      Eigen::Matrix3d dE[6];
      if (JtJ) {
        const Eigen::Matrix3d t_cross = skew(p.t);
        for (int k = 0; k < 3; ++k) {
          const Eigen::Matrix3d axis_cross = skew(Eigen::Vector3d::Unit(k));
          dE[k] = t_cross * axis_cross * p.R;
          dE[3 + k] = axis_cross * p.R;
        }
      }
      double cost = 0;
      for (size_t i = 0; i < x1_.size(); ++i) {
        if (!mask[i]) continue;
        SampsonTerms terms;
        const double s = squared_sampson(E, weights_, x1_[i], x2_[i], &terms);
        if (!std::isfinite(s)) continue;
        cost += loss_.cost(s);
        if (!JtJ) continue;
        const Eigen::Matrix<double, 1, 6> J = sampson_residual_jacobian(E, dE, weights_, x1_[i], x2_[i], terms);
        const double r = terms.residual / std::sqrt(terms.gradient2);
        const double w = loss_.weight(s);
        JtJ->selfadjointView<Eigen::Lower>().rankUpdate(J.transpose(), w);
        *Jtr += (w * r) * J.transpose();
      }
      if (JtJ) *JtJ = JtJ->selfadjointView<Eigen::Lower>();
      return cost;
    });
    const double length = refined.t.norm();
    if (!(length > 0) || !refined.R.allFinite()) return pose;
    refined.t /= length;
    return refined;
  }

  const std::vector<Eigen::Vector3d>& x1() const { return x1_; }
  const std::vector<Eigen::Vector3d>& x2() const { return x2_; }

 private:
  std::vector<Eigen::Vector3d> x1_, x2_;  // (x, y, 1), undistorted
  SampsonWeights weights_;
  double threshold2_;
  CauchyLoss loss_;
  bool ordered_;
};

RelativePoseEstimate failure(std::string reason, size_t num_matches) {
  RelativePoseEstimate estimate;
  estimate.failure_reason = std::move(reason);
  estimate.inliers.assign(num_matches, 0);
  return estimate;
}

}  // namespace

void RelativePoseOptions::check() const {
  ransac.check();
  if (min_inliers < 5) fail("relative pose min_inliers: expected >= 5, got {}", min_inliers);
}

RelativePoseEstimate estimate_relative_pose(const Camera& camera1, const std::vector<Eigen::Vector2d>& points1,
                                            const Camera& camera2, const std::vector<Eigen::Vector2d>& points2,
                                            const RelativePoseOptions& options, const std::vector<float>& scores) {
  options.check();
  camera1.validate();
  camera2.validate();
  if (points1.size() != points2.size()) {
    fail("relative pose: {} points in image 1 but {} in image 2", points1.size(), points2.size());
  }
  if (!scores.empty() && scores.size() != points1.size()) {
    fail("relative pose: {} scores, expected none or {} (one per match)", scores.size(), points1.size());
  }
  const size_t n = points1.size();
  std::vector<Eigen::Vector3d> x1, x2;
  std::vector<int> original;  // match index of each undistorted pair
  for (const int i : order_by_score(static_cast<int>(n), scores)) {
    if (!points1[i].allFinite() || !points2[i].allFinite()) {
      return failure(fmt::format("invalid input: match {} has a non-finite coordinate", i), n);
    }
    const auto p1 = camera1.pixel_to_normalized(points1[i]);
    const auto p2 = camera2.pixel_to_normalized(points2[i]);
    if (!p1 || !p2) continue;
    x1.push_back(p1->homogeneous());
    x2.push_back(p2->homogeneous());
    original.push_back(i);
  }
  if (x1.size() < 5) {
    return failure(fmt::format("too few matches: {} (the five-point solver needs 5)", x1.size()), n);
  }
  const SampsonWeights weights{1 / (camera1.focal_x() * camera1.focal_x()), 1 / (camera1.focal_y() * camera1.focal_y()),
                               1 / (camera2.focal_x() * camera2.focal_x()), 1 / (camera2.focal_y() * camera2.focal_y())};
  RelativePoseProblem problem(std::move(x1), std::move(x2), weights, options.ransac.max_error, !scores.empty());
  const RansacResult<PoseMatrix> ransac = run_lo_ransac(problem, options.ransac);
  RelativePoseEstimate estimate;
  estimate.statistics = ransac.statistics;
  estimate.inliers.assign(n, 0);
  if (!ransac.success) {
    estimate.failure_reason = ransac.failure_reason;
    return estimate;
  }
  const PoseMatrix& pose = ransac.model;
  estimate.cam2_from_cam1 = pose.to_rigid();
  const std::vector<char> mask = problem.inlier_mask(pose);
  std::vector<double> parallax(n, 0);
  for (size_t k = 0; k < mask.size(); ++k) {
    if (!mask[k]) continue;
    estimate.inliers[original[k]] = 1;
    ++estimate.num_inliers;
    // Both rays in camera 2's frame: R x1 from camera 1's centre, x2 from camera 2's.
    const Eigen::Vector3d ray1 = (pose.R * problem.x1()[k]).normalized();
    const Eigen::Vector3d ray2 = problem.x2()[k].normalized();
    parallax[original[k]] = std::atan2(ray1.cross(ray2).norm(), ray1.dot(ray2)) * 180 / std::numbers::pi;
  }
  for (size_t i = 0; i < n; ++i) {
    if (estimate.inliers[i]) estimate.inlier_parallax_deg.push_back(parallax[i]);
  }
  if (estimate.num_inliers < options.min_inliers) {
    estimate.failure_reason =
        fmt::format("too few inliers: {} (min_inliers = {})", estimate.num_inliers, options.min_inliers);
    return estimate;
  }
  estimate.success = true;
  return estimate;
}

}  // namespace obscura
