#include "localize_options.h"

#include <string_view>
#include <utility>

#include "obscura/util/error.h"

namespace obscura::cli {
namespace {

// The flag that sets each LocalizeOptions field the library's checks name.
constexpr std::pair<std::string_view, std::string_view> kFlagOfField[] = {
    {"top_k", "--top-k"},
    {"rerank.shortlist", "--rerank-shortlist"},
    {"rerank.min_inliers", "--rerank-min-inliers"},
    {"matching.matches_per_pair", "--matches-per-pair"},
    {"max_epipolar_error_px", "--max-epipolar-error"},
    {"max_reprojection_error_px", "--max-reprojection-error"},
    {"triangulation.merge_radius_px", "--merge-radius"},
    {"triangulation.gates.min_angle_deg", "--min-triangulation-angle"},
    {"min_inliers", "--min-inliers"},
    {"track_check.min_agreement", "--e5p1-min-track-agreement"},
    {"track_check.min_tracks", "--e5p1-min-tracks"},
    {"track_check.min_epipolar_plane_angle_deg", "--min-epipolar-plane-angle"},
    {"guided.rounds", "--guided-rounds"},
    {"guided.matching.max_epipolar_distance_px", "--guided-max-epipolar-distance"},
    {"guided.matching.ratio", "--guided-ratio"},
    {"ransac.min_iterations", "--ransac-min-iterations"},
    {"ransac.max_iterations", "--ransac-max-iterations"},
    {"refinement.max_error_px", "--refine-max-error"},
};

// options.check(), its message naming the flag instead of the field where one sets it.
void check_naming_flags(const LocalizeOptions& options) {
  try {
    options.check();
  } catch (const Error& e) {
    const std::string_view message = e.what();
    const std::string_view field = message.substr(0, message.find(':'));
    for (const auto& [name, flag] : kFlagOfField) {
      if (field == name) throw Error(std::string(flag) + std::string(message.substr(field.size())));
    }
    throw;
  }
}

}  // namespace

void add_localize_options(CLI::App* command, LocalizeArgs* args) {
  LocalizeOptions& o = args->options;
  command->add_option("--solver", args->solver, "Pose solver: e5p1 (semi-generalized relative pose, the paper's "
                                                "pipeline), lt (local triangulation + P3P) or e5p1+lt (E5+1, and LT's "
                                                "pose where E5+1's is rejected and LT's passes the same track check; "
                                                "results name the solver that gave the pose)")
      ->capture_default_str();
  command->add_option("--top-k", o.top_k, "References retrieved and matched")->capture_default_str();
  command->add_option("--rerank", args->rerank,
                      "Re-rank the retrieved references by two-view verification of their matches: parallax "
                      "(verified first, smallest median parallax of the inliers, i.e. nearest centre, first), "
                      "inliers (most verified inliers first) or off (global similarity only)")
      ->capture_default_str();
  command->add_option("--rerank-shortlist", o.rerank.shortlist,
                      "References retrieved, matched and verified before the best --top-k are kept (0: --top-k; "
                      "more costs their matching)")
      ->capture_default_str();
  command->add_option("--rerank-min-inliers", o.rerank.min_inliers,
                      "Inliers of the two-view relative pose (within --max-epipolar-error) that verify a reference")
      ->capture_default_str();
  command->add_option("--matches-per-pair", o.matching.matches_per_pair, "Most confident matches kept per pair (0: all)")
      ->capture_default_str();
  command->add_option("--max-epipolar-error", o.max_epipolar_error_px, "E5+1 inlier threshold (Sampson, px)")
      ->capture_default_str();
  command->add_option("--max-reprojection-error", o.max_reprojection_error_px, "LT inlier threshold (px)")
      ->capture_default_str();
  command->add_option("--merge-radius", o.triangulation.merge_radius_px, "LT: merge dense query points within this radius (px)")
      ->capture_default_str();
  command->add_option("--min-triangulation-angle", o.triangulation.gates.min_angle_deg, "LT: smallest ray angle (deg)")
      ->capture_default_str();
  command
      ->add_option("--min-inliers", o.min_inliers,
                   "Fewer inliers: not localized (LT on obfuscated maps: unless its pose, with more inliers than "
                   "chance gives, is supported by the tracks completed along its epipolar lines)")
      ->capture_default_str();
  command->add_option("--e5p1-min-track-agreement", o.track_check.min_agreement,
                      "E5+1: reject the pose when fewer than this share of the query points triangulated from the "
                      "references reproject within --max-reprojection-error (0: no check)")
      ->capture_default_str();
  command->add_option("--e5p1-min-tracks", o.track_check.min_tracks,
                      "E5+1: with fewer triangulated points the pose is not refined, and rejected when the check is on")
      ->capture_default_str();
  command->add_option("--min-epipolar-plane-angle", o.track_check.min_epipolar_plane_angle_deg,
                      "Track check on tracks completed along a pose's epipolar lines: count only the query points "
                      "whose references see the query ray in epipolar planes at least this far apart (deg; 0: every "
                      "point)")
      ->capture_default_str();
  command->add_option("--joint-refinement", o.joint_refinement,
                      "Refine the final pose on its points and on the epipolar constraints of every other match "
                      "with the references it used (false: the pose of the points alone)")
      ->capture_default_str();
  command->add_option("--position-test", o.track_check.position_test,
                      "Track check: also need --e5p1-min-tracks agreeing query points that would reproject beyond "
                      "--max-reprojection-error if the query moved by the step between its two nearest references; "
                      "a pose that no more points place is rejected")
      ->capture_default_str();
  command->add_option("--e5p1-track-refinement", o.track_check.refine_pose,
                      "E5+1: re-estimate the pose by P3P from the query points triangulated from its inlier matches")
      ->capture_default_str();
  command->add_option("--e5p1-guided-tracks", o.guided.tracks,
                      "E5+1: also match again along the pose's epipolar lines in every reference, triangulate the "
                      "completed tracks and keep their pose when more of their points agree with it")
      ->capture_default_str();
  command->add_option("--lt-guided-tracks", args->lt_guided_tracks,
                      "LT: also match again along the pose's epipolar lines in every reference, estimate the pose from "
                      "the points three references agree on and keep it when more of them agree with it than with "
                      "LT's: 1, 0, or auto (1 where the map's images are obfuscated)")
      ->check(CLI::IsMember({"auto", "1", "0"}))
      ->capture_default_str();
  command->add_option("--e5p1-scale", args->e5p1_scale,
                      "E5+1: how a sample fixes the scale of the query's translation: consensus (the scale most "
                      "matches with the other references agree with) or sampled (one more match, the paper's sample)")
      ->capture_default_str();
  command->add_option("--guided-rounds", o.guided.rounds,
                      "Rounds of matching again along the epipolar lines of the pose found, then re-estimating")
      ->capture_default_str();
  command->add_option("--guided-max-epipolar-distance", o.guided.matching.max_epipolar_distance_px,
                      "Guided matching: band around each epipolar line (reference px)")
      ->capture_default_str();
  command->add_option("--guided-ratio", o.guided.matching.ratio, "Guided matching: ratio test among the candidates on a line")
      ->capture_default_str();
  command->add_option("--ransac-seed", o.ransac.seed, "Seed of the RANSAC sampler")->capture_default_str();
  command->add_option("--ransac-min-iterations", o.ransac.min_iterations,
                      "Pose RANSAC: samples drawn before the adaptive stop may end it")
      ->capture_default_str();
  command->add_option("--ransac-max-iterations", o.ransac.max_iterations, "Pose RANSAC: most samples drawn")
      ->capture_default_str();
  command->add_option("--refine", args->refine,
                      "Pose refinement after estimation: none, segments (on segment-centroid matches; segment and "
                      "labels schemes) or segments+features (centroid matches added to the feature inliers)")
      ->capture_default_str();
  command->add_option("--refine-max-error", o.refinement.max_error_px, "Refinement inlier threshold (Sampson, px)")
      ->capture_default_str();
}

LocalizeOptions localize_options_from(const LocalizeArgs& args) {
  LocalizeOptions options = args.options;
  options.solver = parse_pose_solver(args.solver, "--solver");
  options.refinement.method = parse_pose_refinement(args.refine, "--refine");
  if (args.lt_guided_tracks != "auto") options.guided.lt_tracks = args.lt_guided_tracks == "1";
  options.e5p1_scale = parse_query_scale(args.e5p1_scale, "--e5p1-scale");
  if (args.rerank == "off") {
    options.rerank.score.reset();
  } else {
    options.rerank.score = parse_rerank_score(args.rerank, "--rerank");
  }
  check_naming_flags(options);
  return options;
}

}  // namespace obscura::cli
