#include "obscura/localization/joint_refinement.h"

#include <cmath>
#include <set>
#include <utility>

#include "obscura/estimators/pose_jacobians.h"
#include "obscura/estimators/pose_refinement.h"
#include "obscura/estimators/sampson_error.h"
#include "obscura/geometry/pose_matrix.h"

namespace obscura {
namespace {

// A point as the refinement uses it: the undistorted query observation.
struct PointTerm {
  Eigen::Vector3d point;
  Eigen::Vector2d normalized;
};

// A match as the refinement uses it: undistorted, homogeneous, with its reference.
struct MatchTerm {
  int reference;
  Eigen::Vector3d query;
  Eigen::Vector3d reference_point;
};

struct ReferenceTerms {
  PoseMatrix ref_from_world;
  SampsonWeights weights;  // reference first, query second, as x_qᵀ E x_r = 0
};

}  // namespace

JointRefinement refine_on_points_and_matches(const Camera& query_camera, const Rigid3d& initial,
                                             const std::vector<QueryPoint3D>& points,
                                             const std::vector<InlierMatches>& matches_per_reference,
                                             const std::vector<PosedReference>& references,
                                             const JointRefinementOptions& options) {
  JointRefinement result;
  result.cam_from_world = initial;
  const PoseMatrix start(initial);
  const double fx = query_camera.focal_x(), fy = query_camera.focal_y();

  // Points within the threshold of the initial pose, and which of their observations
  // their tracks hold (those matches are not counted again).
  std::vector<PointTerm> point_terms;
  std::vector<std::set<std::pair<double, double>>> in_tracks(references.size());
  const double max_reprojection2 = options.max_reprojection_error_px * options.max_reprojection_error_px;
  for (const QueryPoint3D& point : points) {
    const Eigen::Vector3d in_query = start * point.point;
    if (!(in_query.z() > 0) || !((query_camera.project(in_query) - point.query_point).squaredNorm() < max_reprojection2)) {
      continue;
    }
    const std::optional<Eigen::Vector2d> normalized = query_camera.pixel_to_normalized(point.query_point);
    if (!normalized) continue;
    point_terms.push_back({point.point, *normalized});
    result.points.push_back(point);
    for (const int r : point.references) in_tracks[r].emplace(point.query_point.x(), point.query_point.y());
  }

  std::vector<ReferenceTerms> reference_terms;
  for (const PosedReference& reference : references) {
    const Camera& camera = *reference.camera;
    reference_terms.push_back({PoseMatrix(reference.cam_from_world),
                               {1 / (camera.focal_x() * camera.focal_x()), 1 / (camera.focal_y() * camera.focal_y()),
                                1 / (fx * fx), 1 / (fy * fy)}});
  }
  std::vector<MatchTerm> match_terms;
  const double max_epipolar2 = options.max_epipolar_error_px * options.max_epipolar_error_px;
  for (size_t r = 0; r < references.size() && r < matches_per_reference.size(); ++r) {
    const Eigen::Matrix3d E = posed_essential(start, reference_terms[r].ref_from_world, /*with_derivatives=*/false).E;
    for (const auto& [query_pixel, reference_pixel] : matches_per_reference[r]) {
      if (in_tracks[r].count({query_pixel.x(), query_pixel.y()})) continue;
      const std::optional<Eigen::Vector2d> query = query_camera.pixel_to_normalized(query_pixel);
      const std::optional<Eigen::Vector2d> reference = references[r].camera->pixel_to_normalized(reference_pixel);
      if (!query || !reference) continue;
      const MatchTerm term{static_cast<int>(r), query->homogeneous(), reference->homogeneous()};
      if (!(squared_sampson(E, reference_terms[r].weights, term.reference_point, term.query) < max_epipolar2)) continue;
      match_terms.push_back(term);
      result.matches.push_back({static_cast<int>(r), query_pixel, reference_pixel});
    }
  }
  // P3P's refinement needs four points; without them the points no longer hold the
  // position, and the matches alone would let it slide along the camera path.
  if (point_terms.size() < 4) {
    result.points.clear();
    result.matches.clear();
    return result;
  }

  const CauchyLoss loss(options.loss_scale_px);
  const PoseMatrix refined = refine_pose_levenberg_marquardt(
      start, options.max_iterations, [&](const PoseMatrix& pose, Matrix6d* JtJ, Vector6d* Jtr) {
        double cost = 0;
        const auto add = [&](double residual, const Eigen::Matrix<double, 1, 6>* jacobian) {
          const double s = residual * residual;
          cost += loss.cost(s);
          if (!JtJ) return;
          const double w = loss.weight(s);
          JtJ->selfadjointView<Eigen::Lower>().rankUpdate(jacobian->transpose(), w);
          *Jtr += (w * residual) * jacobian->transpose();
        };
        for (const PointTerm& term : point_terms) {
          const Eigen::Vector3d rotated = pose.R * term.point;
          const Eigen::Vector3d x = rotated + pose.t;
          if (!(x.z() > 0)) {
            cost += 2 * loss.cost(max_reprojection2);
            continue;
          }
          const double inverse_z = 1.0 / x.z();
          const double u = x.x() * inverse_z, v = x.y() * inverse_z;
          const Eigen::Matrix<double, 2, 6> jacobian = pinhole_reprojection_jacobian(rotated, x, fx, fy);
          const Eigen::Matrix<double, 1, 6> jx = jacobian.row(0), jy = jacobian.row(1);
          add(fx * (u - term.normalized.x()), &jx);
          add(fy * (v - term.normalized.y()), &jy);
        }
        std::vector<PosedEssential> essentials;
        essentials.reserve(reference_terms.size());
        for (const ReferenceTerms& reference : reference_terms) {
          essentials.push_back(posed_essential(pose, reference.ref_from_world, /*with_derivatives=*/JtJ != nullptr));
        }
        for (const MatchTerm& term : match_terms) {
          const SampsonWeights& weights = reference_terms[term.reference].weights;
          const PosedEssential& essential_r = essentials[term.reference];
          SampsonTerms terms;
          if (!std::isfinite(squared_sampson(essential_r.E, weights, term.reference_point, term.query, &terms))) continue;
          const double residual = terms.residual / std::sqrt(terms.gradient2);
          if (!JtJ) {
            add(residual, nullptr);
            continue;
          }
          const Eigen::Matrix<double, 1, 6> jacobian =
              sampson_residual_jacobian(essential_r.E, essential_r.dE, weights, term.reference_point, term.query, terms);
          add(residual, &jacobian);
        }
        if (JtJ) *JtJ = JtJ->selfadjointView<Eigen::Lower>();
        return cost;
      });
  result.cam_from_world = refined.to_rigid();
  return result;
}

}  // namespace obscura
