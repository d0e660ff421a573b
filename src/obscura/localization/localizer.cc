#include "obscura/localization/localizer.h"

#include <algorithm>
#include <chrono>
#include <map>

#include "obscura/estimators/absolute_pose.h"
#include "obscura/estimators/semi_generalized_pose.h"
#include "obscura/features/extractor.h"
#include "obscura/features/feature_cache.h"
#include "obscura/features/matcher.h"
#include "obscura/io/image_codec.h"
#include "obscura/io/label_map_codec.h"
#include "obscura/localization/guided_matching.h"
#include "obscura/localization/guided_tracks.h"
#include "obscura/localization/local_triangulation.h"
#include "obscura/map/map_config.h"
#include "obscura/localization/query_tracks.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/retrieval/global_descriptors.h"
#include "obscura/retrieval/retrieval_index.h"
#include "obscura/retrieval/vlad.h"
#include "obscura/util/error.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

class Stopwatch {
 public:
  double lap_ms() {
    const auto now = std::chrono::steady_clock::now();
    const double ms = std::chrono::duration<double, std::milli>(now - last_).count();
    last_ = now;
    return ms;
  }
  double total_ms() const {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_ = start_;
};

struct LoadedReference {
  std::string name;
  Camera camera;
  Rigid3d cam_from_world;
  Features features;
  std::string labels;  // compressed label map (segment schemes), decoded when refining
};

std::vector<Eigen::Vector2d> keypoint_positions(const Features& features) {
  std::vector<Eigen::Vector2d> positions;
  positions.reserve(features.keypoints.size());
  for (const Keypoint& keypoint : features.keypoints) positions.emplace_back(keypoint.x, keypoint.y);
  return positions;
}

// A retrieved reference and its matches with the query.
struct Candidate {
  int reference = 0;
  float score = 0;
  std::vector<Match> matches;
  int retrieval_rank = 0;          // position in the global retrieval order
  RerankedCandidate verification;  // with re-ranking
};

// The pixels of each match in the query and the reference, and its confidence, appended to
// a solver's input (ReferenceView, RerankCandidate).
template <typename Correspondences>
void add_matched_pixels(const std::vector<Match>& matches, const Features& query, const Features& reference,
                        Correspondences* out) {
  for (const Match& match : matches) {
    const Keypoint& q = query.keypoints[match.query];
    const Keypoint& r = reference.keypoints[match.reference];
    out->query_points.emplace_back(q.x, q.y);
    out->reference_points.emplace_back(r.x, r.y);
    out->scores.push_back(match.confidence);
  }
}

Candidate retrieved_candidate(int reference, float score) {
  Candidate candidate;
  candidate.reference = reference;
  candidate.score = score;
  return candidate;
}

// References retrieved by global similarity: the re-ranking shortlist, or top_k.
int references_retrieved(const LocalizeOptions& options) {
  return options.rerank ? std::max(options.top_k, options.rerank_shortlist) : options.top_k;
}

nlohmann::json pose_json(const Rigid3d& pose) {
  const Eigen::Quaterniond& q = pose.rotation;
  return {{"qvec", {q.w(), q.x(), q.y(), q.z()}},
          {"tvec", {pose.translation.x(), pose.translation.y(), pose.translation.z()}}};
}

// P3P LO-RANSAC on query points triangulated from the references, with the localizer's
// thresholds and seed; the points' confidences order the PROSAC sampling.
PoseEstimate estimate_pose_from_points(const Camera& camera, const std::vector<QueryPoint3D>& points,
                                       const LocalizeOptions& options, int min_inliers) {
  std::vector<Eigen::Vector2d> points2D;
  std::vector<Eigen::Vector3d> points3D;
  std::vector<float> scores;
  for (const QueryPoint3D& point : points) {
    points2D.push_back(point.query_point);
    points3D.push_back(point.point);
    scores.push_back(point.confidence);
  }
  AbsolutePoseOptions pose_options;
  pose_options.ransac.max_error = options.max_reprojection_error_px;
  pose_options.ransac.seed = options.seed;
  pose_options.ransac.max_iterations = options.ransac_max_iterations;
  pose_options.ransac.min_iterations = std::min(options.ransac_min_iterations, options.ransac_max_iterations);
  pose_options.min_inliers = min_inliers;
  return estimate_absolute_pose(camera, points2D, points3D, pose_options, scores);
}

}  // namespace

PoseSolver parse_pose_solver(const std::string& name) {
  if (name == "e5p1") return PoseSolver::kE5p1;
  if (name == "lt") return PoseSolver::kLocalTriangulation;
  fail("--solver: expected e5p1 or lt, got '{}'", name);
}

std::string pose_solver_name(PoseSolver solver) { return solver == PoseSolver::kE5p1 ? "e5p1" : "lt"; }

PoseRefinement parse_pose_refinement(const std::string& name) {
  if (name == "none") return PoseRefinement::kNone;
  if (name == "segments") return PoseRefinement::kSegments;
  if (name == "segments+features") return PoseRefinement::kSegmentsAndFeatures;
  fail("--refine: expected none, segments or segments+features, got '{}'", name);
}

std::string pose_refinement_name(PoseRefinement refinement) {
  switch (refinement) {
    case PoseRefinement::kSegments: return "segments";
    case PoseRefinement::kSegmentsAndFeatures: return "segments+features";
    case PoseRefinement::kNone: break;
  }
  return "none";
}

void LocalizeOptions::check() const {
  if (top_k < 1) fail("--top-k must be at least 1, got {}", top_k);
  if (rerank_shortlist != 0 && rerank_shortlist < top_k) {
    fail("--rerank-shortlist: expected 0 (top-k) or at least --top-k ({}), got {}", top_k, rerank_shortlist);
  }
  if (rerank_min_inliers < 5) fail("--rerank-min-inliers: expected >= 5, got {}", rerank_min_inliers);
  if (matches_per_pair < 0) fail("matches_per_pair must be >= 0 (0: all)");
  if (min_matches_per_reference < 1) fail("min_matches_per_reference must be at least 1");
  if (!(max_epipolar_error_px > 0) || !(max_reprojection_error_px > 0) || !(max_triangulation_error_px > 0)) {
    fail("error thresholds must be positive");
  }
  if (!(merge_radius_px >= 0)) fail("merge_radius must be >= 0");
  if (!(min_triangulation_angle_deg >= 0)) fail("min_triangulation_angle must be >= 0");
  if (min_inliers < 3) fail("min_inliers must be at least 3");
  if (ransac_max_iterations < 1) fail("--ransac-max-iterations must be at least 1, got {}", ransac_max_iterations);
  if (ransac_min_iterations < 0) fail("--ransac-min-iterations must be >= 0, got {}", ransac_min_iterations);
  if (!(refine_max_error_px > 0)) fail("--refine-max-error must be positive, got {}", refine_max_error_px);
  segment_matching.check();
  if (!(e5p1_min_track_agreement >= 0 && e5p1_min_track_agreement <= 1)) {
    fail("--e5p1-min-track-agreement: expected a fraction in [0, 1], got {}", e5p1_min_track_agreement);
  }
  if (e5p1_min_tracks < 1) fail("--e5p1-min-tracks must be at least 1, got {}", e5p1_min_tracks);
  if (guided_rounds < 0) fail("--guided-rounds must be >= 0, got {}", guided_rounds);
  guided_matching().check();
}

nlohmann::json LocalizeOptions::to_json() const {
  return {{"solver", pose_solver_name(solver)},
          {"top_k", top_k},
          {"rerank", rerank ? rerank_score_name(*rerank) : "off"},
          {"rerank_shortlist", rerank_shortlist},
          {"rerank_min_inliers", rerank_min_inliers},
          {"matches_per_pair", matches_per_pair},
          {"min_matches_per_reference", min_matches_per_reference},
          {"max_epipolar_error_px", max_epipolar_error_px},
          {"max_reprojection_error_px", max_reprojection_error_px},
          {"merge_radius_px", merge_radius_px},
          {"min_triangulation_angle_deg", min_triangulation_angle_deg},
          {"max_triangulation_error_px", max_triangulation_error_px},
          {"min_inliers", min_inliers},
          {"seed", seed},
          {"ransac_min_iterations", ransac_min_iterations},
          {"ransac_max_iterations", ransac_max_iterations},
          {"refine", pose_refinement_name(refine)},
          {"refine_max_error_px", refine_max_error_px},
          {"segment_matching",
           {{"dilation_px", segment_matching.dilation_px},
            {"min_segment_area_px", segment_matching.min_segment_area_px},
            {"drop_frame_segments", segment_matching.drop_frame_segments},
            {"min_pair_matches", segment_matching.min_pair_matches},
            {"min_pair_iou", segment_matching.min_pair_iou}}},
          {"e5p1_min_track_agreement", e5p1_min_track_agreement},
          {"e5p1_min_tracks", e5p1_min_tracks},
          {"e5p1_track_refinement", e5p1_track_refinement},
          {"e5p1_guided_tracks", e5p1_guided_tracks},
          {"e5p1_lt_fallback", e5p1_lt_fallback},
          {"guided_rounds", guided_rounds},
          {"guided_max_epipolar_distance_px", guided_max_epipolar_distance_px},
          {"guided_ratio", guided_ratio}};
}

nlohmann::json StageTimings::to_json() const {
  return {{"obfuscate", obfuscate_ms}, {"extract", extract_ms}, {"retrieve", retrieve_ms},
          {"match", match_ms},         {"rerank", rerank_ms},   {"pose", pose_ms},
          {"total", total_ms}};
}

nlohmann::json LocalizationResult::to_json() const {
  nlohmann::json references_json = nlohmann::json::array();
  for (const ReferenceOutcome& reference : references) {
    nlohmann::json reference_json = {{"name", reference.name},
                                     {"retrieval_score", reference.retrieval_score},
                                     {"matches", reference.matches},
                                     {"inliers", reference.inliers}};
    if (reference.verified) {
      reference_json["verified_inliers"] = reference.verified_inliers;
      reference_json["median_parallax_deg"] = reference.median_parallax_deg;
    }
    references_json.push_back(std::move(reference_json));
  }
  nlohmann::json json = {{"localized", localized},
                         {"inliers", num_inliers},
                         {"references", references_json},
                         {"timings_ms", timings.to_json()}};
  if (localized) {
    json["pose"] = pose_json(cam_from_world);
  } else {
    json["reason"] = reason;
  }
  if (num_points3D > 0) json["points3D"] = num_points3D;
  if (!refinement.is_null()) json["refinement"] = refinement;
  if (num_tracks_agreeing > 0) json["tracks_agreeing"] = num_tracks_agreeing;
  if (tracks_from_guided_matching) json["guided_tracks"] = true;
  if (!solver_fallback.empty()) json["fallback"] = solver_fallback;
  return json;
}

struct Localizer::Impl {
  fs::path models_dir;
  MapMetadata metadata;
  ObfuscationScheme map_scheme;
  ObfuscationScheme query_scheme;
  std::unique_ptr<Obfuscator> query_obfuscator;
  std::unique_ptr<FeatureExtractor> extractor;
  MatcherOptions matcher;
  std::vector<LoadedReference> references;
  std::map<std::string, int> index_of;

  RetrievalConfig retrieval;
  std::unique_ptr<FeatureExtractor> retrieval_extractor;
  std::optional<VladVocabulary> vocabulary;
  std::unique_ptr<RetrievalIndex> index;

  std::optional<Eigen::VectorXf> describe(const cv::Mat& image) const {
    if (!vocabulary) return std::nullopt;
    return vlad_encode(*vocabulary, retrieval_extractor->extract(image));
  }

  std::vector<Candidate> retrieve(const QueryInput& query, const cv::Mat& obfuscated, const LocalizeOptions& options,
                                  std::string* reason) const;
  // Verifies the matched candidates, orders them by options.rerank and keeps top_k.
  void rerank(const QueryInput& query, const Features& features, const LocalizeOptions& options,
              std::vector<Candidate>* candidates) const;
  // Keeps the candidates with enough matches and estimates the pose from them; returns
  // the candidates kept.
  std::vector<Candidate> estimate(const QueryInput& query, const std::vector<Candidate>& candidates, const Features& features,
                const LocalizeOptions& options, LocalizationResult* result) const;
  void estimate_e5p1(const QueryInput& query, const std::vector<Candidate>& candidates, const Features& features,
                     const LocalizeOptions& options, LocalizationResult* result) const;
  // E5+1: triangulated query points refine the pose (e5p1_track_refinement) and check it
  // (e5p1_min_track_agreement); not accepted when there are too few or they reject the
  // pose (result says why when the check is on).
  struct TrackVerdict {
    bool accepted = false;
    bool refined = false;  // P3P on the points gave result->cam_from_world
  };
  TrackVerdict refine_with_tracks(const QueryInput& query, const std::vector<QueryPoint3D>& points,
                                  const Rigid3d& e5p1_pose, const LocalizeOptions& options,
                                  LocalizationResult* result) const;
  void estimate_lt(const QueryInput& query, const std::vector<Candidate>& candidates, const Features& features,
                   const LocalizeOptions& options, LocalizationResult* result) const;
  void refine_with_segments(const QueryInput& query, const cv::Mat& query_labels,
                            const std::vector<Candidate>& candidates, const Features& features,
                            const LocalizeOptions& options, LocalizationResult* result) const;
};

Localizer::Localizer(const fs::path& map_path, const LocalizerSetup& setup) : impl_(std::make_unique<Impl>()) {
  Impl& impl = *impl_;
  impl.models_dir = setup.models_dir;
  MapDatabase map = MapDatabase::open(map_path);
  impl.metadata = map.read_metadata();
  if (impl.metadata.state != "complete") {
    fail("{} is an unfinished map (state '{}'); run `obscura map build` again to finish it", map_path.string(),
         impl.metadata.state);
  }
  impl.map_scheme = ObfuscationScheme::from_json(impl.metadata.obfuscation);
  impl.query_scheme = setup.query_obfuscation ? resolve_scheme(*setup.query_obfuscation) : impl.map_scheme;
  impl.query_obfuscator = make_obfuscator(impl.query_scheme, setup.models_dir);

  const FeatureConfig features = FeatureConfig::from_json(impl.metadata.features);
  impl.extractor = make_extractor(features.extractor, features.params, setup.models_dir);
  impl.matcher = MatcherOptions::for_extractor(impl.extractor->name());
  const std::string signature = impl.extractor->signature();
  for (MapReference& stored : map.read_references(/*with_images=*/false)) {
    LoadedReference reference;
    reference.name = stored.name;
    reference.camera = stored.camera;
    reference.cam_from_world = stored.cam_from_world;
    reference.features =
        deserialize_features(stored.features, map_path.string() + ": reference " + stored.name, signature);
    reference.labels = std::move(stored.labels);
    impl.index_of[reference.name] = static_cast<int>(impl.references.size());
    impl.references.push_back(std::move(reference));
  }
  if (impl.references.empty()) fail("{} holds no reference images", map_path.string());

  impl.retrieval = RetrievalConfig::from_json(impl.metadata.retrieval);
  if (impl.retrieval.method == "vlad") {
    const auto vocabulary = map.get_blob("vlad_vocabulary");
    const auto descriptors = map.get_blob("global_descriptors");
    if (!vocabulary || !descriptors) fail("{}: map has VLAD retrieval but no vocabulary or descriptors", map_path.string());
    impl.vocabulary = deserialize_vlad_vocabulary(*vocabulary, map_path.string());
    impl.retrieval_extractor = make_extractor(impl.retrieval.extractor, {}, setup.models_dir);
    GlobalDescriptorSet set = deserialize_global_descriptors(*descriptors, map_path.string());
    impl.index = std::make_unique<RetrievalIndex>(std::move(set));
  }
}

Localizer::~Localizer() = default;

const MapMetadata& Localizer::metadata() const { return impl_->metadata; }
const ObfuscationScheme& Localizer::map_scheme() const { return impl_->map_scheme; }
const ObfuscationScheme& Localizer::query_scheme() const { return impl_->query_scheme; }
size_t Localizer::num_references() const { return impl_->references.size(); }

std::optional<Eigen::VectorXf> Localizer::global_descriptor(const cv::Mat& original) const {
  if (impl_->retrieval.source != "original") return impl_->describe(obfuscate_query(original, "query", 0));
  return impl_->describe(original);
}

cv::Mat Localizer::obfuscate_query(const cv::Mat& image, const std::string& name, uint64_t seed) const {
  return impl_->query_obfuscator->apply(image, {impl_->models_dir, seed, name}).image;
}

std::vector<Candidate> Localizer::Impl::retrieve(const QueryInput& query, const cv::Mat& obfuscated,
                                                  const LocalizeOptions& options, std::string* reason) const {
  std::vector<Candidate> candidates;
  const int available = static_cast<int>(references.size()) - (index_of.count(query.exclude_reference) ? 1 : 0);
  const int wanted = references_retrieved(options);
  std::optional<Eigen::VectorXf> descriptor = query.global_descriptor;
  if (!descriptor && index) {
    if (retrieval.source == "obfuscated") {
      descriptor = describe(obfuscated);
    } else if (!query.already_obfuscated) {
      descriptor = describe(query.image);
    }
  }
  if (!descriptor || !index) {
    if (available > wanted) {
      *reason = index ? "retrieval needs the query's global descriptor (this map computes them on original images)"
                      : "the map has no retrieval and more references than top-k (or the re-ranking shortlist)";
      return {};
    }
    for (size_t i = 0; i < references.size(); ++i) {
      if (references[i].name != query.exclude_reference) candidates.push_back(retrieved_candidate(static_cast<int>(i), 0.0f));
    }
    return candidates;
  }
  if (descriptor->size() != index->descriptors().dimension()) {
    *reason = fmt::format("global descriptor has {} dimensions, the map's have {}", descriptor->size(),
                          index->descriptors().dimension());
    return {};
  }
  for (const RetrievalHit& hit :
       index->search(*descriptor, wanted, index->descriptors().method, query.exclude_reference)) {
    const auto it = index_of.find(index->descriptors().names[hit.index]);
    if (it != index_of.end()) candidates.push_back(retrieved_candidate(it->second, hit.score));
  }
  return candidates;
}

void Localizer::Impl::estimate_e5p1(const QueryInput& query, const std::vector<Candidate>& candidates,
                                     const Features& features, const LocalizeOptions& options,
                                     LocalizationResult* result) const {
  std::vector<ReferenceView> views;
  for (const Candidate& candidate : candidates) {
    const LoadedReference& reference = references[candidate.reference];
    ReferenceView view;
    view.cam_from_world = reference.cam_from_world;
    view.camera = reference.camera;
    add_matched_pixels(candidate.matches, features, reference.features, &view);
    views.push_back(std::move(view));
  }
  SemiGeneralizedPoseOptions pose_options;
  pose_options.ransac.max_error = options.max_epipolar_error_px;
  pose_options.ransac.seed = options.seed;
  pose_options.ransac.max_iterations = options.ransac_max_iterations;
  pose_options.ransac.min_iterations = std::min(options.ransac_min_iterations, options.ransac_max_iterations);
  pose_options.min_inliers = options.min_inliers;
  const PoseEstimate estimate = estimate_semi_generalized_pose(query.camera, views, pose_options);
  result->num_inliers = estimate.num_inliers;
  for (size_t v = 0; v < candidates.size(); ++v) {
    ReferenceOutcome& outcome = result->references[v];
    if (!estimate.success || v >= estimate.inliers.size()) continue;
    for (size_t m = 0; m < estimate.inliers[v].size(); ++m) {
      if (!estimate.inliers[v][m]) continue;
      ++outcome.inliers;
      outcome.inlier_matches.emplace_back(views[v].query_points[m], views[v].reference_points[m]);
    }
  }
  result->localized = estimate.success;
  result->reason = estimate.success ? "" : estimate.failure_reason;
  result->cam_from_world = estimate.cam_from_world;
  if (!estimate.success || (options.e5p1_min_track_agreement <= 0 && !options.e5p1_track_refinement)) return;

  // The tracks, from the pose's inlier matches only: outliers would add tracks that
  // disagree with any pose.
  std::vector<QueryObservation> observations;
  std::vector<PosedReference> posed;
  for (size_t v = 0; v < candidates.size(); ++v) {
    const LoadedReference& reference = references[candidates[v].reference];
    posed.push_back({&reference.camera, reference.cam_from_world});
    for (size_t m = 0; m < candidates[v].matches.size(); ++m) {
      if (!estimate.inliers[v][m]) continue;
      const Match& match = candidates[v].matches[m];
      observations.push_back({static_cast<int>(v), views[v].query_points[m], views[v].reference_points[m], match.query,
                              match.confidence});
    }
  }
  const auto triangulate = [&](const std::vector<QueryObservation>& tracked) {
    return triangulate_query_tracks(build_query_tracks(tracked, options.merge_radius_px), posed,
                                    {options.min_triangulation_angle_deg, options.max_triangulation_error_px});
  };
  const bool inlier_tracks_accepted =
      refine_with_tracks(query, triangulate(observations), estimate.cam_from_world, options, result).accepted;
  if (!options.e5p1_guided_tracks) return;
  // Match again along the pose's epipolar lines (see guided_tracks.h for why that does not
  // inherit E5+1's scale) and triangulate the completed tracks. When their pose is
  // rejected, a second round matches along the lines of the pose those points gave, whose
  // scale no longer comes from E5+1.
  std::optional<LocalizationResult> from_inlier_tracks;
  if (inlier_tracks_accepted) from_inlier_tracks = *result;
  std::vector<GuidedReference> guided_references;
  for (const Candidate& candidate : candidates) {
    const LoadedReference& reference = references[candidate.reference];
    guided_references.push_back({&reference.camera, reference.cam_from_world, &reference.features});
  }
  result->tracks_from_guided_matching = true;
  Rigid3d guide = estimate.cam_from_world;
  for (int round = 0; round < 2; ++round) {
    std::vector<QueryObservation> completed = observations;
    const std::vector<QueryObservation> guided = match_tracks_along_epipolar_lines(
        features, query.camera, guide, guided_references, options.guided_matching(), options.matches_per_pair);
    completed.insert(completed.end(), guided.begin(), guided.end());
    // Two references triangulate any pair of matches on the query ray's epipolar lines
    // when their centres and the query's are nearly collinear (the layout that makes the
    // scale weak), so a wrong guided match still gives a point, and the share of points
    // agreeing with the right pose would mean little. A third reference that sees the
    // point where the first two put it does not depend on the query: only such points
    // are kept.
    std::vector<QueryPoint3D> points = triangulate(completed);
    std::erase_if(points, [](const QueryPoint3D& point) { return point.references.size() < 3; });
    result->localized = true;
    result->reason.clear();
    const TrackVerdict verdict = refine_with_tracks(query, points, estimate.cam_from_world, options, result);
    if (verdict.accepted || !verdict.refined) break;
    guide = result->cam_from_world;
  }
  // Both poses rest on points triangulated from the references alone; as in RANSAC, the
  // one more of them agree with wins.
  if (from_inlier_tracks &&
      (!result->localized || result->num_tracks_agreeing <= from_inlier_tracks->num_tracks_agreeing)) {
    *result = std::move(*from_inlier_tracks);
  }
}

Localizer::Impl::TrackVerdict Localizer::Impl::refine_with_tracks(const QueryInput& query,
                                                                   const std::vector<QueryPoint3D>& points,
                                                                   const Rigid3d& e5p1_pose,
                                                                   const LocalizeOptions& options,
                                                                   LocalizationResult* result) const {
  result->num_points3D = static_cast<int>(points.size());
  result->num_tracks_agreeing = 0;
  if (static_cast<int>(points.size()) < options.e5p1_min_tracks) {
    // Matches seen in one reference only: the scale rests on a handful of matches.
    if (options.e5p1_min_track_agreement <= 0) return {};
    result->localized = false;
    result->reason = fmt::format("pose rejected: only {} query points triangulated from the references (need {})",
                                 points.size(), options.e5p1_min_tracks);
    return {};
  }
  TrackVerdict verdict;
  result->cam_from_world = e5p1_pose;
  if (options.e5p1_track_refinement) {
    const PoseEstimate refined =
        estimate_pose_from_points(query.camera, points, options, std::min(options.min_inliers, options.e5p1_min_tracks));
    if (refined.success) result->cam_from_world = refined.cam_from_world;
    verdict.refined = refined.success;
  }
  int agreeing = 0;
  const double max_error2 = options.max_reprojection_error_px * options.max_reprojection_error_px;
  for (const QueryPoint3D& point : points) {
    const Eigen::Vector3d in_query = result->cam_from_world * point.point;
    if (in_query.z() <= 0) continue;
    agreeing += (query.camera.project(in_query) - point.query_point).squaredNorm() < max_error2;
  }
  result->num_tracks_agreeing = agreeing;
  if (agreeing < options.e5p1_min_track_agreement * static_cast<double>(points.size())) {
    result->localized = false;
    result->reason = fmt::format(
        "pose rejected: {} of the {} query points triangulated from the references reproject within {} px", agreeing,
        points.size(), options.max_reprojection_error_px);
    return verdict;
  }
  verdict.accepted = true;
  return verdict;
}

void Localizer::Impl::estimate_lt(const QueryInput& query, const std::vector<Candidate>& candidates,
                                   const Features& features, const LocalizeOptions& options,
                                   LocalizationResult* result) const {
  std::vector<QueryObservation> observations;
  std::vector<PosedReference> posed;
  for (size_t c = 0; c < candidates.size(); ++c) {
    const LoadedReference& reference = references[candidates[c].reference];
    posed.push_back({&reference.camera, reference.cam_from_world});
    for (const Match& match : candidates[c].matches) {
      const Keypoint& q = features.keypoints[match.query];
      const Keypoint& r = reference.features.keypoints[match.reference];
      observations.push_back({static_cast<int>(c), Eigen::Vector2d(q.x, q.y), Eigen::Vector2d(r.x, r.y), match.query,
                              match.confidence});
    }
  }
  const std::vector<QueryTrack> tracks = build_query_tracks(observations, options.merge_radius_px);
  const std::vector<QueryPoint3D> points = triangulate_query_tracks(
      tracks, posed, {options.min_triangulation_angle_deg, options.max_triangulation_error_px});
  result->num_points3D = static_cast<int>(points.size());
  if (points.size() < 3) {
    result->reason = fmt::format("too few triangulated points: {} (need matches of one query point in two references)",
                                 points.size());
    return;
  }
  const PoseEstimate estimate = estimate_pose_from_points(query.camera, points, options, options.min_inliers);
  result->num_inliers = estimate.num_inliers;
  if (estimate.success && !estimate.inliers.empty()) {
    for (size_t p = 0; p < points.size(); ++p) {
      if (!estimate.inliers[0][p]) continue;
      for (size_t r = 0; r < points[p].references.size(); ++r) {
        ReferenceOutcome& outcome = result->references[points[p].references[r]];
        ++outcome.inliers;
        outcome.inlier_matches.emplace_back(points[p].query_point, points[p].reference_points[r]);
      }
    }
  }
  result->localized = estimate.success;
  result->reason = estimate.success ? "" : estimate.failure_reason;
  result->cam_from_world = estimate.cam_from_world;
}

void Localizer::Impl::refine_with_segments(const QueryInput& query, const cv::Mat& query_labels,
                                            const std::vector<Candidate>& candidates, const Features& features,
                                            const LocalizeOptions& options, LocalizationResult* result) const {
  nlohmann::json& info = result->refinement;
  info = {{"method", pose_refinement_name(options.refine)}, {"centroid_matches", 0}, {"centroid_inliers", 0},
          {"applied", false}};
  result->unrefined_cam_from_world = result->cam_from_world;
  if (query_labels.empty()) {
    info["skipped"] = "the query has no segment labels (a scheme without segments, or an already obfuscated query)";
    return;
  }
  const ImageSegments query_segments = describe_segments(query_labels);
  const std::vector<Eigen::Vector2d> query_keypoints = keypoint_positions(features);
  const bool with_features = options.refine == PoseRefinement::kSegmentsAndFeatures;
  std::vector<ReferenceView> views;
  std::vector<int> first_centroid;  // per view: index of its first centroid match
  int centroid_matches = 0;
  for (size_t c = 0; c < candidates.size(); ++c) {
    const LoadedReference& reference = references[candidates[c].reference];
    ReferenceView view;
    view.cam_from_world = reference.cam_from_world;
    view.camera = reference.camera;
    if (with_features) {
      for (const auto& [q, r] : result->references[c].inlier_matches) {
        view.query_points.push_back(q);
        view.reference_points.push_back(r);
      }
    }
    first_centroid.push_back(static_cast<int>(view.query_points.size()));
    if (!reference.labels.empty()) {
      const ImageSegments reference_segments =
          describe_segments(decode_label_map(reference.labels, "map reference " + reference.name));
      std::vector<std::pair<int, int>> matches;
      for (const Match& match : candidates[c].matches) matches.emplace_back(match.query, match.reference);
      for (const CentroidMatch& match :
           match_segment_centroids(query_segments, query_keypoints, reference_segments,
                                   keypoint_positions(reference.features), matches, options.segment_matching)) {
        view.query_points.push_back(match.query_centroid);
        view.reference_points.push_back(match.reference_centroid);
        ++centroid_matches;
      }
    }
    views.push_back(std::move(view));
  }
  info["centroid_matches"] = centroid_matches;
  if (centroid_matches == 0) {
    info["skipped"] = "no segment pairs (the map stores no label maps, or no segments share matches)";
    return;
  }
  const PoseEstimate refined =
      refine_semi_generalized_pose(query.camera, views, result->cam_from_world, options.refine_max_error_px);
  int centroid_inliers = 0;
  for (size_t v = 0; v < views.size(); ++v) {
    for (size_t m = first_centroid[v]; m < refined.inliers[v].size(); ++m) centroid_inliers += refined.inliers[v][m];
  }
  info["centroid_inliers"] = centroid_inliers;
  // The refinement leaves the pose as it is with fewer than six matches to work with.
  info["applied"] = refined.num_inliers >= 6;
  result->cam_from_world = refined.cam_from_world;
}

LocalizationResult Localizer::localize(const QueryInput& query, const LocalizeOptions& options) const {
  options.check();
  query.camera.validate();
  const Impl& impl = *impl_;
  Stopwatch clock;
  LocalizationResult result;
  if (query.image.empty()) fail("query {}: empty image", query.name);
  if (query.image.cols != query.camera.width || query.image.rows != query.camera.height) {
    fail("query {}: image is {}x{} but the camera is {}x{}", query.name, query.image.cols, query.image.rows,
         query.camera.width, query.camera.height);
  }

  cv::Mat query_labels;
  if (query.already_obfuscated) {
    result.obfuscated_query = query.image;
  } else {
    const ObfuscatedImage obfuscated = impl.query_obfuscator->apply(query.image, {impl.models_dir, query.seed, query.name});
    query_labels = obfuscated.labels;
    // A client sends the image encoded; lossy encodings change what the server sees.
    result.obfuscated_query = decode_image(encode_image(obfuscated.image, auto_image_format(obfuscated)), {}, query.name);
  }
  result.timings.obfuscate_ms = clock.lap_ms();

  const Features features = impl.extractor->extract(result.obfuscated_query);
  result.timings.extract_ms = clock.lap_ms();

  std::vector<Candidate> candidates = impl.retrieve(query, result.obfuscated_query, options, &result.reason);
  result.timings.retrieve_ms = clock.lap_ms();
  if (candidates.empty()) {
    if (result.reason.empty()) result.reason = "no reference images to match";
    result.timings.total_ms = clock.total_ms();
    return result;
  }

  MatcherOptions matcher = impl.matcher;
  matcher.top_n = options.matches_per_pair;
  for (size_t c = 0; c < candidates.size(); ++c) {
    candidates[c].retrieval_rank = static_cast<int>(c);
    candidates[c].matches = match_features(features, impl.references[candidates[c].reference].features, matcher);
  }
  result.timings.match_ms = clock.lap_ms();
  if (options.rerank) {
    impl.rerank(query, features, options, &candidates);
  } else if (static_cast<int>(candidates.size()) > options.top_k) {
    candidates.resize(options.top_k);
  }
  std::vector<std::string> retrieved;
  for (const Candidate& candidate : candidates) retrieved.push_back(impl.references[candidate.reference].name);
  // The pose estimators take the references as a set, but their random sampling follows
  // the input order; in the global retrieval order, re-ranking changes a pose only
  // through the references it keeps.
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& a, const Candidate& b) { return a.retrieval_rank < b.retrieval_rank; });
  result.timings.rerank_ms = clock.lap_ms();

  std::vector<Candidate> usable = impl.estimate(query, candidates, features, options, &result);
  result.timings.pose_ms = clock.lap_ms();

  for (int round = 0; round < options.guided_rounds && result.localized; ++round) {
    std::vector<Candidate> guided = candidates;
    for (Candidate& candidate : guided) {
      const LoadedReference& reference = impl.references[candidate.reference];
      candidate.matches = match_along_epipolar_lines(features, query.camera, result.cam_from_world, reference.features,
                                                     reference.camera, reference.cam_from_world,
                                                     options.guided_matching());
      keep_most_confident(candidate.matches, options.matches_per_pair);
    }
    result.timings.match_ms += clock.lap_ms();
    LocalizationResult refined;
    refined.obfuscated_query = result.obfuscated_query;
    refined.timings = result.timings;
    std::vector<Candidate> guided_usable = impl.estimate(query, guided, features, options, &refined);
    refined.timings.pose_ms += clock.lap_ms();
    // A failed round keeps the pose it started from.
    if (!refined.localized) break;
    result = std::move(refined);
    usable = std::move(guided_usable);
  }
  if (result.localized && options.refine != PoseRefinement::kNone) {
    impl.refine_with_segments(query, query_labels, usable, features, options, &result);
    result.timings.pose_ms += clock.lap_ms();
  }
  // Reported best first, as retrieved and re-ranked.
  std::stable_sort(result.references.begin(), result.references.end(),
                   [&](const ReferenceOutcome& a, const ReferenceOutcome& b) {
                     return std::find(retrieved.begin(), retrieved.end(), a.name) <
                            std::find(retrieved.begin(), retrieved.end(), b.name);
                   });
  result.retrieved = std::move(retrieved);
  result.timings.total_ms = clock.total_ms();
  return result;
}

std::vector<Candidate> Localizer::Impl::estimate(const QueryInput& query, const std::vector<Candidate>& candidates,
                               const Features& features, const LocalizeOptions& options,
                               LocalizationResult* result) const {
  std::vector<Candidate> usable;
  result->references.clear();
  for (const Candidate& candidate : candidates) {
    ReferenceOutcome outcome;
    outcome.name = references[candidate.reference].name;
    outcome.retrieval_score = candidate.score;
    outcome.verified = candidate.verification.verified;
    outcome.verified_inliers = candidate.verification.num_inliers;
    outcome.median_parallax_deg = candidate.verification.median_parallax_deg;
    outcome.matches = static_cast<int>(candidate.matches.size());
    if (outcome.matches >= options.min_matches_per_reference) {
      usable.push_back(candidate);
      result->references.push_back(std::move(outcome));
    }
  }
  if (usable.size() < 2) {
    result->reason = fmt::format("too few references with at least {} matches: {} of {} retrieved",
                                 options.min_matches_per_reference, usable.size(), candidates.size());
  } else if (options.solver == PoseSolver::kE5p1) {
    estimate_e5p1(query, usable, features, options, result);
    if (!result->localized && options.e5p1_lt_fallback) {
      // The track refinement is local triangulation restricted to the E5+1 inliers; when
      // no E5+1 pose survives, the same estimator runs on all matches.
      LocalizationResult fallback;
      fallback.references = result->references;
      for (ReferenceOutcome& outcome : fallback.references) {
        outcome.inliers = 0;
        outcome.inlier_matches.clear();
      }
      estimate_lt(query, usable, features, options, &fallback);
      if (fallback.localized) {
        result->solver_fallback = fmt::format("lt (e5p1: {})", result->reason);
        result->localized = true;
        result->reason.clear();
        result->cam_from_world = fallback.cam_from_world;
        result->num_inliers = fallback.num_inliers;
        result->num_points3D = fallback.num_points3D;
        result->num_tracks_agreeing = 0;
        result->references = std::move(fallback.references);
      }
    }
  } else {
    estimate_lt(query, usable, features, options, result);
  }
  return usable;
}

void Localizer::Impl::rerank(const QueryInput& query, const Features& features, const LocalizeOptions& options,
                              std::vector<Candidate>* candidates) const {
  RerankingOptions rerank_options;
  rerank_options.score = *options.rerank;
  rerank_options.max_epipolar_error_px = options.max_epipolar_error_px;
  rerank_options.min_inliers = options.rerank_min_inliers;
  rerank_options.seed = options.seed;
  std::vector<RerankCandidate> inputs;
  for (const Candidate& candidate : *candidates) {
    const LoadedReference& reference = references[candidate.reference];
    RerankCandidate input;
    input.camera = reference.camera;
    input.retrieval_score = candidate.score;
    add_matched_pixels(candidate.matches, features, reference.features, &input);
    inputs.push_back(std::move(input));
  }
  std::vector<Candidate> reranked;
  for (const RerankedCandidate& verification : rerank_by_verification(query.camera, inputs, rerank_options)) {
    if (static_cast<int>(reranked.size()) == options.top_k) break;
    reranked.push_back(std::move((*candidates)[verification.candidate]));
    reranked.back().verification = verification;
  }
  *candidates = std::move(reranked);
}

}  // namespace obscura
