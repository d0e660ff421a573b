#include "obscura/localization/localizer.h"

#include <algorithm>
#include <optional>

#include <fmt/format.h>

#include "obscura/features/opencv_extractor.h"
#include "obscura/io/image_codec.h"
#include "obscura/localization/candidates.h"
#include "obscura/localization/e5p1_localization.h"
#include "obscura/localization/imported_candidates.h"
#include "obscura/localization/joint_refinement.h"
#include "obscura/localization/lt_localization.h"
#include "obscura/localization/pose_confidence.h"
#include "obscura/localization/pose_uncertainty.h"
#include "obscura/localization/segment_refinement.h"
#include "obscura/map/loaded_map.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/util/error.h"
#include "obscura/util/parallel.h"
#include "obscura/util/stopwatch.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

void check_query(const QueryInput& query) {
  query.camera.validate();
  if (query.image.empty()) fail("query {}: empty image", query.name);
  if (query.image.cols != query.camera.width || query.image.rows != query.camera.height) {
    fail("query {}: image is {}x{} but the camera is {}x{}", query.name, query.image.cols, query.image.rows,
         query.camera.width, query.camera.height);
  }
}

struct ObfuscatedQuery {
  cv::Mat image;   // as the server sees it
  cv::Mat labels;  // segment schemes, when obfuscated here
};

ObfuscatedQuery obfuscate(const Obfuscator& obfuscator, const fs::path& models_dir, const QueryInput& query) {
  if (query.already_obfuscated) return {query.image, {}};
  const ObfuscatedImage obfuscated = obfuscator.apply(query.image, {models_dir, query.seed, query.name});
  // A client sends the image encoded; lossy encodings change what the server sees, and
  // lossless ones do not, so only those are worth the round trip.
  const ImageFormat format = auto_image_format(obfuscated);
  if (is_lossless(format)) return {obfuscated.image, obfuscated.labels};
  return {decode_image(encode_image(obfuscated.image, format), {}, query.name), obfuscated.labels};
}

// The pose from the references with enough matches, by the chosen solver.
struct Solved {
  std::vector<Candidate> usable;
  PoseHypothesis pose;
};

Solved solve(const LoadedMap& map, const Camera& camera, const Features& features,
             const std::vector<Candidate>& candidates, const LocalizeOptions& options) {
  Solved solved{usable_candidates(candidates, options.matching), {}};
  const std::vector<Candidate>& usable = solved.usable;
  if (usable.size() < 2) {
    solved.pose.reason = fmt::format("too few references with at least {} matches: {} of {} retrieved",
                                     options.matching.min_matches_per_reference, usable.size(), candidates.size());
    return solved;
  }
  if (options.solver == PoseSolver::kLocalTriangulation) {
    solved.pose = localize_lt(map, camera, features, usable, options);
    return solved;
  }
  solved.pose = localize_e5p1(map, camera, features, usable, options);
  if (solved.pose.localized || options.solver != PoseSolver::kE5p1ThenLt) return solved;
  // LT triangulates from all matches where E5+1's tracks came from its inliers only, so it
  // can stand where E5+1's pose failed; its pose must pass the check E5+1's had to pass.
  // A pose E5+1 found and its check rejected (it had min_inliers inliers) often has the
  // right rotation where its translation is wrong: on wide baselines its scale and
  // direction of travel rest on few right matches. LT tries that rotation when its own
  // pose fails.
  std::optional<Eigen::Matrix3d> e5p1_rotation;
  if (solved.pose.num_inliers >= options.min_inliers && solved.pose.cam_from_world.rotation.coeffs().allFinite()) {
    e5p1_rotation = solved.pose.cam_from_world.rotation.normalized().toRotationMatrix();
  }
  PoseHypothesis fallback = localize_lt(map, camera, features, usable, options, e5p1_rotation);
  if (!fallback.localized || !fallback.tracks_pass_check) {
    const std::string lt_reason =
        fallback.localized ? fmt::format("track check: {} of {} points seen by three references agree",
                                         fallback.num_tracks_agreeing, fallback.num_tracks_checked)
                           : fallback.reason;
    solved.pose.reason = fmt::format("{}; lt: {}", solved.pose.reason, lt_reason);
    return solved;
  }
  fallback.solver_fallback = fmt::format("lt (e5p1: {})", solved.pose.reason);
  solved.pose = std::move(fallback);
  return solved;
}

// Every match of the query with each usable reference, as (query pixel, reference pixel).
std::vector<InlierMatches> matched_points(const LoadedMap& map, const Features& features, const Solved& solved) {
  std::vector<InlierMatches> points;
  for (const Candidate& candidate : solved.usable) {
    points.push_back(matched_pixels(features, map.references[candidate.reference].features, candidate.matches));
  }
  return points;
}

// What localize() reports per reference: the usable candidates with the pose's inliers,
// best first as retrieved and re-ranked.
std::vector<ReferenceOutcome> reference_outcomes(const LoadedMap& map, const Solved& solved,
                                                 std::vector<InlierMatches> matched,
                                                 const std::vector<std::string>& retrieved) {
  std::vector<ReferenceOutcome> outcomes;
  for (size_t c = 0; c < solved.usable.size(); ++c) {
    const Candidate& candidate = solved.usable[c];
    ReferenceOutcome outcome;
    outcome.name = map.references[candidate.reference].name;
    outcome.retrieval_score = candidate.score;
    outcome.verified = candidate.verification.verified;
    outcome.verified_inliers = candidate.verification.num_inliers;
    outcome.median_parallax_deg = candidate.verification.median_parallax_deg;
    outcome.matches = static_cast<int>(candidate.matches.size());
    outcome.matched_points = std::move(matched[c]);
    if (c < solved.pose.inlier_matches.size()) outcome.inlier_matches = solved.pose.inlier_matches[c];
    outcome.inliers = static_cast<int>(outcome.inlier_matches.size());
    outcomes.push_back(std::move(outcome));
  }
  const auto rank = [&](const ReferenceOutcome& outcome) {
    return std::find(retrieved.begin(), retrieved.end(), outcome.name) - retrieved.begin();
  };
  std::stable_sort(outcomes.begin(), outcomes.end(),
                   [&](const ReferenceOutcome& a, const ReferenceOutcome& b) { return rank(a) < rank(b); });
  return outcomes;
}

void report_pose(const PoseHypothesis& pose, const LocalizeOptions& options, LocalizationResult* result) {
  result->localized = pose.localized;
  if (!pose.localized && pose.rejected_by_track_check) result->rejected_cam_from_world = pose.cam_from_world;
  result->reason = pose.reason;
  result->cam_from_world = pose.cam_from_world;
  result->num_inliers = pose.num_inliers;
  result->ransac = pose.ransac;
  result->solver = pose.solver;
  result->confidence = pose_confidence(pose, options.track_check);
  result->num_points3D = pose.num_points3D;
  result->num_tracks_checked = pose.num_tracks_checked;
  result->num_tracks_agreeing = pose.num_tracks_agreeing;
  result->num_tracks_placing = pose.num_tracks_placing;
  result->tracks_from_guided_matching = pose.tracks_from_guided_matching;
  result->solver_fallback = pose.solver_fallback;
}

// The answered pose refined on its points and every other match (with
// options.joint_refinement), and its covariance from the points.
void refine_and_describe(const LoadedMap& map, const Camera& camera, const Solved& solved,
                         const std::vector<InlierMatches>& matched, const LocalizeOptions& options,
                         LocalizationResult* result) {
  const std::vector<PosedReference> posed = posed_references(map, solved.usable);
  const std::vector<QueryPoint3D>* points = &solved.pose.support_points;
  JointRefinement refined;
  if (options.joint_refinement) {
    JointRefinementOptions joint;
    joint.max_reprojection_error_px = options.max_reprojection_error_px;
    joint.max_epipolar_error_px = options.max_epipolar_error_px;
    refined = refine_on_points_and_matches(camera, result->cam_from_world, *points, matched, posed, joint);
    result->cam_from_world = refined.cam_from_world;
    result->joint_refinement = {static_cast<int>(refined.points.size()), static_cast<int>(refined.matches.size())};
    points = &refined.points;
  }
  // From the points alone: counting the matches too gives covariances several times too
  // small on every scene (the errors of keypoints along one border are not independent),
  // while the points' covariance holds the refined pose's true centre as often as it held
  // the points' own pose's (docs/accuracy.md, "How precisely a pose is placed").
  result->uncertainty =
      pose_uncertainty(camera, result->cam_from_world, *points, posed, options.max_reprojection_error_px);
}

}  // namespace

struct Localizer::Impl {
  Impl(const fs::path& map_path, const LocalizerSetup& setup)
      : models_dir(setup.models_dir),
        map(map_path, setup.models_dir),
        query_scheme(setup.query_obfuscation ? resolve_scheme(*setup.query_obfuscation) : map.scheme),
        query_obfuscator(make_obfuscator(query_scheme, setup.models_dir)) {}

  fs::path models_dir;
  LoadedMap map;
  ObfuscationScheme query_scheme;
  std::unique_ptr<Obfuscator> query_obfuscator;
};

Localizer::Localizer(const fs::path& map_path, const LocalizerSetup& setup)
    : impl_(std::make_unique<Impl>(map_path, setup)) {}

Localizer::~Localizer() = default;

const MapMetadata& Localizer::metadata() const { return impl_->map.metadata; }
const ObfuscationScheme& Localizer::map_scheme() const { return impl_->map.scheme; }
const ObfuscationScheme& Localizer::query_scheme() const { return impl_->query_scheme; }
size_t Localizer::num_references() const { return impl_->map.references.size(); }

const std::string& Localizer::feature_signature() const { return impl_->map.feature_signature; }

std::vector<std::string> Localizer::reference_image_names() const {
  std::vector<std::string> names;
  for (const LoadedReference& reference : impl_->map.references) names.push_back(reference.name);
  return names;
}

std::optional<Rigid3d> Localizer::reference_pose(const std::string& name) const {
  const auto it = impl_->map.index_of.find(name);
  if (it == impl_->map.index_of.end()) return std::nullopt;
  return impl_->map.references[it->second].cam_from_world;
}

std::optional<Eigen::VectorXf> Localizer::global_descriptor(const cv::Mat& original) const {
  if (impl_->map.retrieval.source != RetrievalSource::kOriginal) return impl_->map.describe(obfuscate_query(original, "query", 0));
  if (impl_->query_scheme.method == "original") {
    // The photo as sent, as localize() describes it.
    QueryInput sent;
    sent.name = "query";
    sent.image = original;
    return impl_->map.describe(obfuscate(*impl_->query_obfuscator, impl_->models_dir, sent).image);
  }
  return impl_->map.describe(original);
}

cv::Mat Localizer::obfuscate_query(const cv::Mat& image, const std::string& name, uint64_t seed) const {
  return impl_->query_obfuscator->apply(image, {impl_->models_dir, seed, name}).image;
}

LocalizationResult Localizer::localize(const QueryInput& query, const LocalizeOptions& options) const {
  options.check();
  check_query(query);
  const LoadedMap& map = impl_->map;
  Stopwatch clock;
  LocalizationResult result;
  StageTimings& timings = result.timings;

  // The descriptor of the original photo does not depend on the obfuscation: with two
  // threads it is computed beside obfuscation and extraction. For the original scheme it
  // is of the photo as sent (what the client describes too, client.cc), and then the
  // features matched usually give it (RootSIFT is root-normalized SIFT).
  const bool photo_descriptor = !query.shortlist && !query.global_descriptor && map.index &&
                                map.retrieval.source == RetrievalSource::kOriginal && !query.already_obfuscated;
  const bool describe_sent_photo = photo_descriptor && impl_->query_scheme.method == "original";
  ObfuscatedQuery obfuscated;
  Features features;
  std::optional<Eigen::VectorXf> descriptor;
  const auto obfuscate_and_extract = [&] {
    Stopwatch stage;
    obfuscated = obfuscate(*impl_->query_obfuscator, impl_->models_dir, query);
    timings.obfuscate_ms = stage.lap_ms();
    features = query_features(map, query, obfuscated.image);
    timings.extract_ms = stage.lap_ms();
  };
  const auto describe_photo = [&] {
    Stopwatch stage;
    descriptor = map.describe(query.image);
    timings.descriptor_ms = stage.lap_ms();
  };
  if (photo_descriptor && !describe_sent_photo && options.threads > 1) {
    parallel_for(2, 2, [&](size_t task) { task == 0 ? obfuscate_and_extract() : describe_photo(); });
  } else {
    obfuscate_and_extract();
    if (photo_descriptor && !describe_sent_photo) describe_photo();
  }
  result.obfuscated_query = obfuscated.image;
  clock.lap_ms();
  if (describe_sent_photo) {
    descriptor = map.extractor && is_root_sift_of(*map.retrieval_extractor, *map.extractor)
                     ? vlad_encode(*map.vocabulary, root_sift_from_sift(features))
                     : map.describe(obfuscated.image);
  } else if (!photo_descriptor && !query.shortlist) {
    descriptor = query_descriptor(map, query, obfuscated.image);
  }
  timings.descriptor_ms += clock.lap_ms();

  Retrieved retrieved = query.shortlist ? shortlisted_candidates(map, query, options)
                                        : retrieve_candidates(map, query, descriptor, options);
  timings.retrieve_ms = clock.lap_ms();
  if (retrieved.candidates.empty()) {
    result.reason = retrieved.reason.empty() ? "no reference images to match" : retrieved.reason;
    timings.total_ms = clock.total_ms();
    return result;
  }

  if (query.matches) {
    assign_imported_matches(map, features, query.name, *query.matches, options.matching.matches_per_pair,
                            &retrieved.candidates);
  } else {
    match_candidates(map, features, options.matching.matches_per_pair, options.threads, &retrieved.candidates);
  }
  timings.match_ms = clock.lap_ms();

  std::vector<Candidate> candidates =
      rerank_candidates(map, query.camera, features, options, std::move(retrieved.candidates));
  result.retrieved = reference_names(map, candidates);
  sort_by_retrieval_rank(&candidates);
  timings.rerank_ms = clock.lap_ms();

  Solved solved = solve(map, query.camera, features, candidates, options);
  timings.pose_ms = clock.lap_ms();
  for (int round = 0; round < options.guided.rounds && solved.pose.localized; ++round) {
    const std::vector<Candidate> guided =
        guided_candidates(map, query.camera, features, solved.pose.cam_from_world, options, candidates);
    timings.match_ms += clock.lap_ms();
    Solved again = solve(map, query.camera, features, guided, options);
    timings.pose_ms += clock.lap_ms();
    if (!again.pose.localized) break;  // a failed round keeps the pose it started from
    solved = std::move(again);
  }

  report_pose(solved.pose, options, &result);
  std::vector<InlierMatches> matched = matched_points(map, features, solved);
  if (solved.pose.localized && !solved.pose.support_points.empty()) {
    refine_and_describe(map, query.camera, solved, matched, options, &result);
    timings.pose_ms += clock.lap_ms();
  }
  result.references = reference_outcomes(map, solved, std::move(matched), result.retrieved);
  if (solved.pose.localized && options.refinement.method != PoseRefinement::kNone) {
    const RefinedPose refined = refine_with_segments(map, query.camera, obfuscated.labels, features, solved.usable,
                                                     solved.pose.inlier_matches, result.cam_from_world,
                                                     options.refinement);
    result.unrefined_cam_from_world = result.cam_from_world;
    result.cam_from_world = refined.cam_from_world;
    result.refinement = refined.report;
    if (refined.report.applied) result.uncertainty.reset();
    timings.pose_ms += clock.lap_ms();
  }
  timings.total_ms = clock.total_ms();
  return result;
}

}  // namespace obscura
