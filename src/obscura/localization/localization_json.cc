#include "obscura/localization/localization_json.h"

namespace obscura {
namespace {

nlohmann::json timings_to_json(const StageTimings& timings) {
  return {{"obfuscate", timings.obfuscate_ms}, {"descriptor", timings.descriptor_ms},
          {"extract", timings.extract_ms},     {"retrieve", timings.retrieve_ms},
          {"match", timings.match_ms},         {"rerank", timings.rerank_ms},
          {"pose", timings.pose_ms},           {"total", timings.total_ms}};
}

nlohmann::json refinement_to_json(const RefinementReport& report) {
  nlohmann::json json = {{"method", pose_refinement_name(report.method)},
                         {"centroid_matches", report.centroid_matches},
                         {"centroid_inliers", report.centroid_inliers},
                         {"applied", report.applied}};
  if (!report.skipped.empty()) json["skipped"] = report.skipped;
  return json;
}

nlohmann::json reference_to_json(const ReferenceOutcome& reference) {
  nlohmann::json json = {{"name", reference.name},
                         {"retrieval_score", reference.retrieval_score},
                         {"matches", reference.matches},
                         {"inliers", reference.inliers}};
  if (reference.verified) {
    json["verified_inliers"] = reference.verified_inliers;
    json["median_parallax_deg"] = reference.median_parallax_deg;
  }
  return json;
}

nlohmann::json matrix_rows(const Eigen::MatrixXd& matrix) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < matrix.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < matrix.cols(); ++c) row.push_back(matrix(r, c));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json uncertainty_to_json(const PoseUncertainty& uncertainty) {
  const Eigen::Vector3d direction = uncertainty.least_determined_direction();
  return {{"position_sigma", uncertainty.position_sigma()},
          {"orientation_sigma_deg", uncertainty.orientation_sigma_deg()},
          {"least_determined_direction", {direction.x(), direction.y(), direction.z()}},
          {"pixel_sigma", uncertainty.pixel_sigma},
          {"points", uncertainty.num_points},
          {"covariance", matrix_rows(uncertainty.covariance)}};
}

}  // namespace

nlohmann::json pose_to_json(const Rigid3d& pose) {
  const Eigen::Quaterniond& q = pose.rotation;
  return {{"qvec", {q.w(), q.x(), q.y(), q.z()}},
          {"tvec", {pose.translation.x(), pose.translation.y(), pose.translation.z()}}};
}

nlohmann::json localize_options_to_json(const LocalizeOptions& options) {
  const SegmentMatchingOptions& segments = options.refinement.segment_matching;
  return {{"solver", pose_solver_name(options.solver)},
          {"top_k", options.top_k},
          {"rerank", options.rerank.score ? rerank_score_name(*options.rerank.score) : "off"},
          {"rerank_shortlist", options.rerank.shortlist},
          {"rerank_min_inliers", options.rerank.min_inliers},
          {"matches_per_pair", options.matching.matches_per_pair},
          {"min_matches_per_reference", options.matching.min_matches_per_reference},
          {"max_epipolar_error_px", options.max_epipolar_error_px},
          {"max_reprojection_error_px", options.max_reprojection_error_px},
          {"merge_radius_px", options.triangulation.merge_radius_px},
          {"min_triangulation_angle_deg", options.triangulation.gates.min_angle_deg},
          {"max_triangulation_error_px", options.triangulation.gates.max_error_px},
          {"min_inliers", options.min_inliers},
          {"seed", options.ransac.seed},
          {"ransac_min_iterations", options.ransac.min_iterations},
          {"ransac_max_iterations", options.ransac.max_iterations},
          {"e5p1_scale", query_scale_name(options.e5p1_scale)},
          {"refine", pose_refinement_name(options.refinement.method)},
          {"refine_max_error_px", options.refinement.max_error_px},
          {"segment_matching",
           {{"dilation_px", segments.dilation_px},
            {"min_segment_area_px", segments.min_segment_area_px},
            {"drop_frame_segments", segments.drop_frame_segments},
            {"min_pair_matches", segments.min_pair_matches},
            {"min_pair_iou", segments.min_pair_iou}}},
          {"e5p1_min_track_agreement", options.track_check.min_agreement},
          {"e5p1_min_tracks", options.track_check.min_tracks},
          {"min_epipolar_plane_angle_deg", options.track_check.min_epipolar_plane_angle_deg},
          {"position_test", options.track_check.position_test},
          {"e5p1_track_refinement", options.track_check.refine_pose},
          {"joint_refinement", options.joint_refinement},
          {"e5p1_guided_tracks", options.guided.tracks},
          {"lt_guided_tracks", options.guided.lt_tracks ? nlohmann::json(*options.guided.lt_tracks) : "auto"},
          {"guided_rounds", options.guided.rounds},
          {"guided_max_epipolar_distance_px", options.guided.matching.max_epipolar_distance_px},
          {"guided_ratio", options.guided.matching.ratio}};
}

nlohmann::json localization_result_to_json(const LocalizationResult& result) {
  nlohmann::json references = nlohmann::json::array();
  for (const ReferenceOutcome& reference : result.references) references.push_back(reference_to_json(reference));
  nlohmann::json json = {{"localized", result.localized},
                         {"inliers", result.num_inliers},
                         {"references", references},
                         {"timings_ms", timings_to_json(result.timings)}};
  if (result.localized) {
    json["pose"] = pose_to_json(result.cam_from_world);
    json["solver"] = pose_solver_name(result.solver);
    json["confidence"] = result.confidence;
    if (result.uncertainty) json["uncertainty"] = uncertainty_to_json(*result.uncertainty);
  } else {
    json["reason"] = result.reason;
  }
  if (result.ransac.iterations > 0) {
    json["ransac"] = {{"iterations", result.ransac.iterations}, {"inlier_ratio", result.ransac.inlier_ratio}};
  }
  if (result.num_points3D > 0) json["points3D"] = result.num_points3D;
  if (result.refinement) json["refinement"] = refinement_to_json(*result.refinement);
  if (result.joint_refinement) {
    json["joint_refinement"] = {{"points", result.joint_refinement->points},
                                {"matches", result.joint_refinement->matches}};
  }
  if (result.num_tracks_checked > 0) {
    json["tracks_checked"] = result.num_tracks_checked;
    json["tracks_agreeing"] = result.num_tracks_agreeing;
    if (result.num_tracks_placing) json["tracks_placing"] = *result.num_tracks_placing;
  }
  if (result.tracks_from_guided_matching) json["guided_tracks"] = true;
  if (!result.solver_fallback.empty()) json["fallback"] = result.solver_fallback;
  return json;
}

}  // namespace obscura
