#include "obscura/estimators/semi_generalized_pose.h"

#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>

#include "obscura/estimators/lo_ransac.h"
#include "obscura/estimators/match_order.h"
#include "obscura/estimators/pose_jacobians.h"
#include "obscura/estimators/pose_refinement.h"
#include "obscura/estimators/sampson_error.h"
#include "obscura/estimators/scale_consensus.h"
#include "obscura/geometry/pose_matrix.h"
#include "obscura/geometry/skew.h"
#include "obscura/solvers/e5p1.h"
#include "obscura/solvers/essential_5pt.h"
#include "obscura/solvers/essential_decomposition.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

// The matches of each other view that vote on a sample's scale: its best-scored ones
// (the first, in PROSAC order). One parameter needs few votes, and the search sorts them
// once per relative pose; all matches still score the scaled pose.
constexpr int kScaleMatchesPerView = 32;

// Matches of all views, flattened; each view's matches are contiguous (best first when
// scored) and its data carries the Sampson weights 1/f² of both images.
struct ViewData {
  PoseMatrix ref_from_world;
  int begin = 0, size = 0;
  SampsonWeights weights;  // first: the reference image, second: the query
};

class SemiGeneralizedProblem {
 public:
  using Model = PoseMatrix;  // query_from_world
  struct Sample {
    int view_a, view_b;  // view_b: -1 when the scale is found by consensus
    int matches_a[5];
    int match_b;
  };

  SemiGeneralizedProblem(std::vector<ViewData> views, std::vector<Eigen::Vector3d> query, std::vector<Eigen::Vector3d> reference,
                         double max_error, bool ordered, QueryScale scale)
      : views_(std::move(views)),
        query_(std::move(query)),
        reference_(std::move(reference)),
        threshold2_(max_error * max_error),
        loss_(max_error),
        ordered_(ordered),
        scale_(scale) {
    for (int v = 0; v < static_cast<int>(views_.size()); ++v) {
      if (views_[v].size >= 5) {
        eligible_a_.push_back(v);
        num_eligible_matches_ += views_[v].size;
      }
      if (views_[v].size >= 1) with_matches_.push_back(v);
    }
    if (scale_ == QueryScale::kConsensus) {
      scale_events_.reserve(4 * kScaleMatchesPerView * views_.size());
      for (const ViewData& a : views_) {
        for (const ViewData& b : views_) a_from_b_.push_back(a.ref_from_world * b.ref_from_world.inverse());
      }
    }
  }

  // With the scale found by consensus, a minimal sample is the five matches with A.
  int sample_size() const { return scale_ == QueryScale::kConsensus ? 5 : 6; }
  int num_data() const { return static_cast<int>(query_.size()); }
  bool ordered_by_score() const { return ordered_; }

  // A: a view with >= 5 matches, chosen with probability proportional to its matches;
  // B (sampled scale only): any other view with matches, uniformly.
  bool draw_sample(RansacSampler& sampler, Sample* sample) {
    if (eligible_a_.empty() || with_matches_.size() < 2) return false;
    int pick = sampler.uniform(num_eligible_matches_);
    int a = 0;
    for (const int v : eligible_a_) {
      if (pick < views_[v].size) {
        a = v;
        break;
      }
      pick -= views_[v].size;
    }
    sample->view_a = a;
    sample->view_b = -1;
    if (scale_ == QueryScale::kSampled) {
      int b = with_matches_[sampler.uniform(static_cast<int>(with_matches_.size()) - 1)];
      if (b == a) b = with_matches_.back();
      sample->view_b = b;
    }
    sampler.draw(views_[a].size, 5, sample->matches_a);
    for (int& m : sample->matches_a) m += views_[a].begin;
    if (scale_ == QueryScale::kConsensus) return true;
    const ViewData& b = views_[sample->view_b];
    int one;
    sampler.draw(b.size, 1, &one);
    sample->match_b = b.begin + one;
    return true;
  }

  void generate(const Sample& sample, std::vector<Model>* models) {
    if (scale_ == QueryScale::kConsensus) {
      generate_with_scale_consensus(sample, models);
      return;
    }
    E5p1Sample minimal;
    for (int i = 0; i < 5; ++i) {
      minimal.query_a[i] = query_[sample.matches_a[i]];
      minimal.reference_a[i] = reference_[sample.matches_a[i]];
    }
    minimal.query_b = query_[sample.match_b];
    minimal.reference_b = reference_[sample.match_b];
    minimal.a_from_world = views_[sample.view_a].ref_from_world;
    minimal.b_from_world = views_[sample.view_b].ref_from_world;
    std::array<PoseMatrix, 10> poses;
    const int n = e5p1(minimal, &poses);
    for (int i = 0; i < n; ++i) models->push_back(poses[i]);
  }

  // The five-point relative poses of the query and A, each scaled by the consensus of
  // every other view's matches (scale_consensus.h).
  void generate_with_scale_consensus(const Sample& sample, std::vector<Model>* models) {
    std::array<Eigen::Vector3d, 5> query_a, reference_a;
    for (int i = 0; i < 5; ++i) {
      query_a[i] = query_[sample.matches_a[i]];
      reference_a[i] = reference_[sample.matches_a[i]];
    }
    std::array<Eigen::Matrix3d, 10> essentials;
    const int num_essentials = essential_5pt(reference_a, query_a, &essentials);
    const ViewData& a = views_[sample.view_a];
    for (int e = 0; e < num_essentials; ++e) {
      std::array<PoseMatrix, 4> relative;  // query_from_a with |t| = 1
      const int num_relative =
          relative_poses_from_essential(essentials[e], reference_a.data(), query_a.data(), 5, &relative);
      for (int r = 0; r < num_relative; ++r) {
        const Eigen::Matrix3d& R = relative[r].R;
        const Eigen::Vector3d& t = relative[r].t;
        const Eigen::Matrix3d t_cross = skew(t);
        scale_events_.clear();
        for (int v = 0; v < static_cast<int>(views_.size()); ++v) {
          const ViewData& b = views_[v];
          if (v == sample.view_a || b.size == 0) continue;
          const PoseMatrix& a_from_b = a_from_b_[sample.view_a * views_.size() + v];
          const Eigen::Matrix3d R_query_b = R * a_from_b.R;
          const Eigen::Matrix3d E0 = skew(R * a_from_b.t) * R_query_b;
          const Eigen::Matrix3d E1 = t_cross * R_query_b;
          for (int i = b.begin; i < b.begin + std::min(b.size, kScaleMatchesPerView); ++i) {
            append_inlier_scales(E0, E1, b.weights, reference_[i], query_[i], threshold2_, &scale_events_);
          }
        }
        const std::optional<ScaleConsensus> consensus = scale_of_most_intervals(&scale_events_);
        if (!consensus) continue;
        models->push_back({R * a.ref_from_world.R, R * a.ref_from_world.t + consensus->scale * t});
      }
    }
  }

  // The chance that draw_sample gives only inliers of `pose`: view A is drawn in
  // proportion to its matches and its five matches uniformly; with a sampled scale, the
  // sixth match is drawn uniformly from a view B drawn uniformly from the others.
  double all_inlier_probability(const PoseMatrix& pose) const {
    const std::vector<char> mask = inlier_mask(pose);
    std::vector<int> inliers(views_.size(), 0);
    double ratio_sum = 0;
    for (const int v : with_matches_) {
      const ViewData& view = views_[v];
      for (int i = view.begin; i < view.begin + view.size; ++i) inliers[v] += mask[i];
      ratio_sum += static_cast<double>(inliers[v]) / view.size;
    }
    double probability = 0;
    for (const int a : eligible_a_) {
      const ViewData& view = views_[a];
      // Five distinct matches, drawn without replacement.
      double five = 1;
      for (int k = 0; k < 5; ++k) five *= std::max(0, inliers[a] - k) / static_cast<double>(view.size - k);
      double scale = 1;
      if (scale_ == QueryScale::kSampled) {
        scale = (ratio_sum - static_cast<double>(inliers[a]) / view.size) / (with_matches_.size() - 1);
      }
      probability += static_cast<double>(view.size) / num_eligible_matches_ * five * scale;
    }
    return probability;
  }

  // E of query_from_ref for one view: x_qᵀ E x_r = 0.
  static Eigen::Matrix3d essential(const PoseMatrix& query_from_world, const ViewData& view) {
    return posed_essential(query_from_world, view.ref_from_world, /*with_derivatives=*/false).E;
  }

  RansacScore score(const PoseMatrix& pose, double bound) const {
    MsacScore score(threshold2_, bound);
    for (const ViewData& view : views_) {
      if (view.size == 0) continue;
      const Eigen::Matrix3d E = essential(pose, view);
      for (int i = view.begin; i < view.begin + view.size; ++i) {
        if (!score.add(squared_sampson(E, view.weights, reference_[i], query_[i]))) return score.result();
      }
    }
    return score.result();
  }

  std::vector<char> inlier_mask(const PoseMatrix& pose) const {
    std::vector<char> mask(query_.size(), 0);
    for (const ViewData& view : views_) {
      if (view.size == 0) continue;
      const Eigen::Matrix3d E = essential(pose, view);
      for (int i = view.begin; i < view.begin + view.size; ++i) {
        mask[i] = squared_sampson(E, view.weights, reference_[i], query_[i]) < threshold2_;
      }
    }
    return mask;
  }

  PoseMatrix refine(const PoseMatrix& pose, int iterations) const {
    const std::vector<char> mask = inlier_mask(pose);
    int num_active = 0;
    for (char m : mask) num_active += m;
    if (num_active < 6) return pose;
    return refine_pose_levenberg_marquardt(pose, iterations, [&](const PoseMatrix& p, Matrix6d* JtJ, Vector6d* Jtr) {
      double cost = 0;
      for (const ViewData& view : views_) {
        if (view.size == 0) continue;
        const PosedEssential essential_and_derivatives =
            posed_essential(p, view.ref_from_world, /*with_derivatives=*/JtJ != nullptr);
        const Eigen::Matrix3d& E = essential_and_derivatives.E;
        const auto& dE = essential_and_derivatives.dE;
        for (int i = view.begin; i < view.begin + view.size; ++i) {
          if (!mask[i]) continue;
          SampsonTerms terms;
          if (!std::isfinite(squared_sampson(E, view.weights, reference_[i], query_[i], &terms))) continue;
          const double r = terms.residual * (1.0 / std::sqrt(terms.gradient2));
          const double s = r * r;
          cost += loss_.cost(s);
          if (!JtJ) continue;
          const Eigen::Matrix<double, 1, 6> J =
              sampson_residual_jacobian(E, dE, view.weights, reference_[i], query_[i], terms);
          const double w = loss_.weight(s);
          JtJ->selfadjointView<Eigen::Lower>().rankUpdate(J.transpose(), w);
          *Jtr += (w * r) * J.transpose();
        }
      }
      if (JtJ) *JtJ = JtJ->selfadjointView<Eigen::Lower>();
      return cost;
    });
  }

  const std::vector<ViewData>& views() const { return views_; }

 private:
  std::vector<ViewData> views_;
  std::vector<Eigen::Vector3d> query_, reference_;  // (x, y, 1), undistorted
  double threshold2_;
  CauchyLoss loss_;
  bool ordered_;
  QueryScale scale_;
  std::vector<ScaleEvent> scale_events_;  // scratch of generate_with_scale_consensus
  std::vector<PoseMatrix> a_from_b_;      // consensus: [a * views + b], the views' relative poses
  std::vector<int> eligible_a_, with_matches_;
  int num_eligible_matches_ = 0;
};

// Undistorts and flattens the matches; views keep their order, matches are sorted by
// score. `original` receives the (view, match) of each flattened match.
void flatten_views(const Camera& query_camera, const std::vector<ReferenceView>& views, std::vector<ViewData>* data_out,
                   std::vector<Eigen::Vector3d>* query_out, std::vector<Eigen::Vector3d>* reference_out,
                   std::vector<std::pair<int, int>>* original_out) {
  std::vector<ViewData>& data = *data_out;
  std::vector<Eigen::Vector3d>& query = *query_out;
  std::vector<Eigen::Vector3d>& reference = *reference_out;
  std::vector<std::pair<int, int>>& original = *original_out;
  data.resize(views.size());
  const double wqx = 1 / (query_camera.focal_x() * query_camera.focal_x());
  const double wqy = 1 / (query_camera.focal_y() * query_camera.focal_y());
  for (size_t v = 0; v < views.size(); ++v) {
    const ReferenceView& view = views[v];
    ViewData& d = data[v];
    d.ref_from_world = PoseMatrix(view.cam_from_world);
    d.begin = static_cast<int>(query.size());
    d.weights = {1 / (view.camera.focal_x() * view.camera.focal_x()),
                 1 / (view.camera.focal_y() * view.camera.focal_y()), wqx, wqy};
    for (const int i : order_by_score(static_cast<int>(view.query_points.size()), view.scores)) {
      const auto q = query_camera.pixel_to_normalized(view.query_points[i]);
      const auto r = view.camera.pixel_to_normalized(view.reference_points[i]);
      if (!q || !r) continue;
      query.push_back(q->homogeneous());
      reference.push_back(r->homogeneous());
      original.emplace_back(static_cast<int>(v), i);
    }
    d.size = static_cast<int>(query.size()) - d.begin;
  }

}

PoseEstimate failure(std::string reason) {
  PoseEstimate estimate;
  estimate.failure_reason = std::move(reason);
  return estimate;
}

}  // namespace

QueryScale parse_query_scale(const std::string& name, const std::string& field) {
  if (name == "sampled") return QueryScale::kSampled;
  if (name == "consensus") return QueryScale::kConsensus;
  fail("{}: expected sampled or consensus, got '{}'", field, name);
}

std::string query_scale_name(QueryScale scale) { return scale == QueryScale::kSampled ? "sampled" : "consensus"; }

void SemiGeneralizedPoseOptions::check() const {
  ransac.check();
  if (min_inliers < 6) fail("semi-generalized pose min_inliers: expected >= 6, got {}", min_inliers);
}

PoseEstimate estimate_semi_generalized_pose(const Camera& query_camera, const std::vector<ReferenceView>& views,
                                            const SemiGeneralizedPoseOptions& options) {
  options.check();
  query_camera.validate();
  bool any_scores = false;
  for (size_t v = 0; v < views.size(); ++v) {
    const ReferenceView& view = views[v];
    view.camera.validate();
    if (view.query_points.size() != view.reference_points.size()) {
      fail("semi-generalized pose: view {} has {} query_points but {} reference_points", v, view.query_points.size(),
           view.reference_points.size());
    }
    if (!view.scores.empty() && view.scores.size() != view.query_points.size()) {
      fail("semi-generalized pose: view {} has {} scores, expected none or {} (one per match)", v, view.scores.size(),
           view.query_points.size());
    }
    any_scores = any_scores || !view.scores.empty();
    if (!view.cam_from_world.rotation.coeffs().allFinite() || !view.cam_from_world.translation.allFinite()) {
      return failure(fmt::format("invalid input: view {} has a non-finite pose", v));
    }
    for (size_t i = 0; i < view.query_points.size(); ++i) {
      if (!view.query_points[i].allFinite() || !view.reference_points[i].allFinite()) {
        return failure(fmt::format("invalid input: view {} match {} has a non-finite coordinate", v, i));
      }
    }
  }

  std::vector<ViewData> data;
  std::vector<Eigen::Vector3d> query, reference;
  std::vector<std::pair<int, int>> original;
  flatten_views(query_camera, views, &data, &query, &reference, &original);

  int max_matches = 0, views_with_matches = 0;
  for (const ViewData& d : data) {
    max_matches = std::max(max_matches, d.size);
    views_with_matches += d.size > 0;
  }
  if (max_matches < 5) {
    return failure(fmt::format(
        "too few matches: no reference view has 5 matches (most: {}); E5+1 needs 5 with one view and 1 with another",
        max_matches));
  }
  if (views_with_matches < 2) {
    return failure("too few matches: only one reference view has matches; E5+1 needs a second view to fix the scale");
  }
  // Reference centres that all coincide leave the scale of the query translation free.
  double spread = 0, extent = 0;
  Eigen::Vector3d first_center = Eigen::Vector3d::Zero();
  bool have_first = false;
  for (const ViewData& d : data) {
    if (d.size == 0) continue;
    const Eigen::Vector3d c = d.ref_from_world.center();
    if (!have_first) {
      first_center = c;
      have_first = true;
    }
    spread = std::max(spread, (c - first_center).norm());
    extent = std::max(extent, d.ref_from_world.t.norm());
  }
  if (!(spread > 1e-9 * std::max(extent, 1e-300))) {
    return failure("degenerate: the reference views share one camera centre, so the scale of the query translation is not observable");
  }

  SemiGeneralizedProblem problem(std::move(data), std::move(query), std::move(reference), options.ransac.max_error, any_scores,
                                 options.scale);
  const RansacResult<PoseMatrix> ransac = run_lo_ransac(problem, options.ransac);
  PoseEstimate estimate;
  estimate.statistics = ransac.statistics;
  if (!ransac.success) {
    estimate.failure_reason = ransac.failure_reason;
    return estimate;
  }
  estimate.inliers.resize(views.size());
  for (size_t v = 0; v < views.size(); ++v) estimate.inliers[v].assign(views[v].query_points.size(), 0);
  const std::vector<char> mask = problem.inlier_mask(ransac.model);
  for (size_t i = 0; i < mask.size(); ++i) estimate.inliers[original[i].first][original[i].second] = mask[i];
  estimate.num_inliers = ransac.statistics.num_inliers;
  estimate.cam_from_world = ransac.model.to_rigid();
  if (estimate.num_inliers < options.min_inliers) {
    estimate.failure_reason = fmt::format("too few inliers: {} (min_inliers = {})", estimate.num_inliers, options.min_inliers);
    return estimate;
  }
  estimate.success = true;
  return estimate;
}

PoseEstimate refine_semi_generalized_pose(const Camera& query_camera, const std::vector<ReferenceView>& views,
                                          const Rigid3d& initial, double max_error_px, int max_iterations) {
  query_camera.validate();
  if (!(max_error_px > 0)) fail("semi-generalized pose refinement: max_error must be positive, got {}", max_error_px);
  if (max_iterations < 1) fail("semi-generalized pose refinement: max_iterations must be at least 1");
  for (size_t v = 0; v < views.size(); ++v) {
    views[v].camera.validate();
    if (views[v].query_points.size() != views[v].reference_points.size()) {
      fail("semi-generalized pose refinement: view {} has {} query_points but {} reference_points", v,
           views[v].query_points.size(), views[v].reference_points.size());
    }
  }
  std::vector<ViewData> data;
  std::vector<Eigen::Vector3d> query, reference;
  std::vector<std::pair<int, int>> original;
  flatten_views(query_camera, views, &data, &query, &reference, &original);
  const SemiGeneralizedProblem problem(std::move(data), std::move(query), std::move(reference), max_error_px, false,
                                       QueryScale::kSampled);
  const PoseMatrix refined = problem.refine(PoseMatrix(initial), max_iterations);
  PoseEstimate estimate;
  estimate.success = true;
  estimate.cam_from_world = refined.to_rigid();
  estimate.inliers.resize(views.size());
  for (size_t v = 0; v < views.size(); ++v) estimate.inliers[v].assign(views[v].query_points.size(), 0);
  const std::vector<char> mask = problem.inlier_mask(refined);
  for (size_t i = 0; i < mask.size(); ++i) {
    estimate.inliers[original[i].first][original[i].second] = mask[i];
    estimate.num_inliers += mask[i];
  }
  return estimate;
}

}  // namespace obscura
