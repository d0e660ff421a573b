#include "obscura/eval/evaluation.h"

#include <algorithm>
#include <fstream>
#include <mutex>
#include <set>

#include "obscura/eval/bandwidth.h"
#include "obscura/eval/retrieval_accuracy.h"
#include "obscura/eval/true_matches.h"
#include "obscura/eval/uncertainty_calibration.h"
#include "obscura/features/draw_matches.h"
#include "obscura/features/feature_cache.h"
#include "obscura/io/colmap_model.h"
#include "obscura/io/image_codec.h"
#include "obscura/localization/localization_json.h"
#include "obscura/map/map_database.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/atomic_folder.h"
#include "obscura/util/error.h"
#include "obscura/util/parallel.h"
#include "obscura/util/random.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

std::vector<std::string> read_query_list(const fs::path& file) {
  std::ifstream in(file);
  if (!in) fail("--protocol list: cannot open {}", file.string());
  std::vector<std::string> names;
  std::string line;
  while (std::getline(in, line)) {
    const size_t start = line.find_first_not_of(" \t\r");
    if (start == std::string::npos || line[start] == '#') continue;
    const size_t end = line.find_first_of(" \t\r", start);
    names.push_back(line.substr(start, end == std::string::npos ? std::string::npos : end - start));
  }
  if (names.empty()) fail("{}: lists no query images", file.string());
  return names;
}

// The obfuscated query beside a reference, at most 150 of the pose's inlier matches
// drawn, as a JPEG at most `width` pixels wide.
std::string draw_inlier_matches(const cv::Mat& query, const cv::Mat& reference, const ReferenceOutcome& outcome,
                                int width) {
  const size_t step = std::max<size_t>(1, outcome.inlier_matches.size() / 150);
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> drawn;
  for (size_t i = 0; i < outcome.inlier_matches.size(); i += step) drawn.push_back(outcome.inlier_matches[i]);
  const std::vector<MatchVerdict> inliers(drawn.size(), MatchVerdict::kCorrect);
  EncodeOptions encode;
  encode.jpeg_quality = 80;
  return encode_image(draw_matched_points(query, reference, drawn, inliers, width), ImageFormat::jpg, encode);
}

// A map built from another model (ground truth instead of SfM, say) with the same images
// must not be reused: its reference poses must be those of `model`. Nor one whose
// features another extractor version made (a changed default keeps the settings JSON
// but not the features' signature).
bool map_references_match(MapDatabase& map, const ColmapModel& model, const std::string& feature_signature) {
  bool first = true;
  for (const MapReference& reference : map.read_references(/*with_images=*/false)) {
    const ColmapImage* image = model.find_image(reference.name);
    if (!image) return false;
    const Rigid3d& a = image->cam_from_world;
    const Rigid3d& b = reference.cam_from_world;
    if (!a.rotation.isApprox(b.rotation, 1e-12) || !(a.translation - b.translation).isZero(1e-9)) return false;
    if (first) {
      try {
        deserialize_features(reference.features, reference.name, feature_signature);
      } catch (const Error&) {
        return false;
      }
      first = false;
    }
  }
  return true;
}

ReportTable refinement_table(const nlohmann::json& refinement) {
  ReportTable table;
  table.title = fmt::format("Pose refinement ({}): with and without, over the same queries ({} refined)",
                            refinement.value("method", "?"), refinement.value("applied", 0));
  table.header = {"", "localized", "median position (m)", "median orientation (deg)"};
  for (const auto& [key, recall] : refinement["with"]["recall"].items()) table.header.push_back("recall " + key);
  auto number = [](const nlohmann::json& value, const char* format) {
    return value.is_number() ? fmt::format(fmt::runtime(format), value.get<double>()) : std::string("inf");
  };
  for (const char* side : {"without", "with"}) {
    const nlohmann::json& accuracy = refinement[side];
    std::vector<std::string> row = {std::string(side) + " refinement",
                                    fmt::format("{}/{}", accuracy["localized"].get<int>(), accuracy["queries"].get<int>()),
                                    number(accuracy["median_position_error_m"], "{:.4f}"),
                                    number(accuracy["median_orientation_error_deg"], "{:.3f}")};
    for (const auto& [key, recall] : accuracy["recall"].items()) row.push_back(number(recall, "{:.3f}"));
    table.rows.push_back(std::move(row));
  }
  return table;
}

// Each used reference's true matches ("true_matches", "chance_matches") and their sums over
// the query, against the references' true poses in `model` (references it does not hold
// are not judged, and neither are those at the query's own centre).
void judge_matches_by_truth(const ColmapModel& model, const Camera& query_camera, const Rigid3d& query_truth,
                            const std::vector<ReferenceOutcome>& references, double max_px, nlohmann::json* details) {
  int agreeing = 0;
  double by_chance = 0;
  nlohmann::json& reported = (*details)["references"];
  for (size_t r = 0; r < references.size() && r < reported.size(); ++r) {
    const ColmapImage* truth = model.find_image(references[r].name);
    if (!truth) continue;
    const std::optional<TrueMatches> judged = true_matches(query_camera, query_truth, model.camera_of(*truth),
                                                           truth->cam_from_world, references[r].matched_points, max_px);
    if (!judged) continue;
    reported[r]["true_matches"] = judged->agreeing;
    reported[r]["chance_matches"] = judged->by_chance;
    agreeing += judged->agreeing;
    by_chance += judged->by_chance;
  }
  (*details)["true_matches"] = agreeing;
  (*details)["chance_matches"] = by_chance;
}

}  // namespace

EvaluationProtocol EvaluationProtocol::parse(const std::string& text, const std::string& field) {
  EvaluationProtocol protocol;
  if (text == "leave-one-out") return protocol;
  if (text.rfind("list:", 0) != 0 || text.size() == 5) {
    fail("{}: expected leave-one-out or list:QUERIES.txt, got '{}'", field, text);
  }
  protocol.kind = Kind::kQueryList;
  protocol.query_list = text.substr(5);
  return protocol;
}

std::string EvaluationProtocol::to_string() const {
  return kind == Kind::kLeaveOneOut ? "leave-one-out" : "list:" + query_list.string();
}

void EvaluationOptions::check() const {
  if (jobs < 1) fail("--jobs must be at least 1");
  imports.check();
  parse_thresholds(thresholds);
  localize.check();
}

nlohmann::json EvaluationOptions::to_json() const {
  nlohmann::json json = {{"images", images_dir.string()},
                         {"model", model_dir.string()},
                         {"protocol", protocol.to_string()},
                         {"obfuscation", map_obfuscation.to_json()},
                         {"query_obfuscation", query_obfuscation ? query_obfuscation->to_json() : map_obfuscation.to_json()},
                         {"features", features.to_json()},
                         {"retrieval", retrieval.to_json()},
                         {"localize", localize_options_to_json(localize)},
                         {"thresholds", thresholds},
                         {"seed", seed}};
  if (!shard.whole()) json["shard"] = shard.to_string();
  if (!map_model_dir.empty()) json["map_model"] = map_model_dir.string();
  if (!map_path.empty()) json["map"] = map_path.string();
  for (const auto& [key, file] : {std::pair{"features", &imports.features}, {"matches", &imports.matches},
                                  {"pairs", &imports.pairs}, {"global_descriptors", &imports.global_descriptors}}) {
    if (!file->empty()) json["imported"][key] = file->string();
  }
  return json;
}

EvaluationOutput run_evaluation(const EvaluationOptions& options, const fs::path& out_dir,
                                const EvaluationProgress& progress) {
  options.check();
  const ColmapModel model = read_colmap_model(options.model_dir);
  std::vector<std::string> names;
  for (const auto& [id, image] : model.images) names.push_back(image.name);
  std::sort(names.begin(), names.end());
  const fs::path map_model_dir = options.map_model_dir.empty() ? options.model_dir : options.map_model_dir;
  const ColmapModel map_model = options.map_model_dir.empty() ? model : read_colmap_model(map_model_dir);
  std::set<std::string> map_names;
  for (const auto& [id, image] : map_model.images) map_names.insert(image.name);

  const bool leave_one_out = options.protocol.kind == EvaluationProtocol::Kind::kLeaveOneOut;
  std::vector<std::string> queries;
  if (leave_one_out) {
    queries = names;
  } else {
    queries = read_query_list(options.protocol.query_list);
    std::sort(queries.begin(), queries.end());
    for (const std::string& query : queries) {
      if (!model.find_image(query)) {
        fail("{}: query {} is not in the model {}", options.protocol.query_list.string(), query,
             options.model_dir.string());
      }
    }
  }
  std::vector<std::string> selected;
  for (size_t i = 0; i < queries.size(); ++i) {
    if (options.shard.contains(i)) selected.push_back(queries[i]);
  }

  fs::create_directories(out_dir);
  const bool shared_map = !options.map_path.empty();
  const fs::path map_path = shared_map ? options.map_path : out_dir / "map.obscura";
  if (shared_map && map_path.has_parent_path()) fs::create_directories(map_path.parent_path());
  MapBuildOptions build;
  build.images_dir = options.images_dir;
  build.model_dir = map_model_dir;
  build.obfuscation = options.map_obfuscation;
  build.features = options.features;
  build.retrieval = options.retrieval;
  build.seed = options.seed;
  build.jobs = options.jobs;
  build.models_dir = options.models_dir;
  if (!leave_one_out) build.exclude = queries;
  int64_t expected_references = static_cast<int64_t>(map_names.size());
  for (const std::string& excluded : build.exclude) expected_references -= map_names.count(excluded);
  if (expected_references < 2) {
    fail("{}: the map would hold {} reference images; localization needs at least 2", map_model_dir.string(),
         expected_references);
  }
  if (fs::exists(map_path)) {
    // Reuse a map from an earlier run only when it was built with the same settings.
    MapDatabase existing = MapDatabase::open(map_path);
    const MapMetadata metadata = existing.read_metadata();
    const bool same = metadata.obfuscation == resolve_scheme(options.map_obfuscation).to_json() &&
                      metadata.features == options.features.to_json() &&
                      same_retrieval_settings(metadata.retrieval, options.retrieval) &&
                      metadata.seed == options.seed &&
                      existing.count_references() == expected_references &&
                      map_references_match(existing, map_model, feature_signature(options.features, options.models_dir));
    if (!same && shared_map) {
      fail("{}: this map was built with other settings (obfuscation, features, retrieval, seed, reference "
           "poses or the set of references) than this evaluation; give another --map or remove it (maps of private "
           "schemes built before their retrieval descriptor's default became max_size=640 are reused with "
           "--retrieval-feature-set max_size=1600)",
           map_path.string());
    }
    if (!same) fs::remove(map_path);
  }
  if (!fs::exists(map_path)) build_map(build, map_path, progress.map);

  LocalizerSetup setup;
  setup.models_dir = options.models_dir;
  setup.query_obfuscation = options.query_obfuscation;
  const Localizer localizer(map_path, setup);
  const QueryImports imports(options.imports, localizer);
  for (const std::string& name : selected) imports.check_query(name);
  // The map's references with their true poses, to judge retrieval by camera centres.
  std::vector<PosedName> posed_references;
  for (const std::string& name : map_names) {
    const ColmapImage* truth = model.find_image(name);
    if (truth && std::find(build.exclude.begin(), build.exclude.end(), name) == build.exclude.end()) {
      posed_references.push_back({name, truth->cam_from_world});
    }
  }

  EvaluationOutput output;
  output.config = options.to_json();
  output.queries.resize(selected.size());
  std::vector<LocalizationResult> results(selected.size());
  std::mutex progress_mutex;
  size_t done = 0;
  if (progress.queries) progress.queries(0, selected.size());
  parallel_for(selected.size(), options.jobs, [&](size_t i) {
    const ColmapImage& image = *model.find_image(selected[i]);
    QueryInput query;
    query.name = image.name;
    query.image = read_image(options.images_dir / image.name);
    query.camera = model.camera_of(image);
    query.seed = options.seed;
    if (leave_one_out) query.exclude_reference = image.name;
    LocalizeOptions localize = options.localize;
    localize.ransac.seed = image_seed(options.localize.ransac.seed, image.name);
    imports.add_to(&query, localize);
    results[i] = localizer.localize(query, localize);
    const LocalizationResult& result = results[i];

    EvaluatedQuery& evaluated = output.queries[i];
    evaluated.outcome = make_outcome(image.name, result.localized ? &result.cam_from_world : nullptr,
                                     image.cam_from_world, result.timings.total_ms);
    if (result.localized) evaluated.estimate = result.cam_from_world;
    evaluated.reason = result.reason;
    evaluated.details = localization_result_to_json(result);
    evaluated.details.erase("pose");
    evaluated.details.erase("localized");
    evaluated.details.erase("reason");
    evaluated.details["query_bytes"] = query_encoding_bytes(result.obfuscated_query);
    std::vector<PosedName> candidates;
    for (const PosedName& reference : posed_references) {
      if (reference.name != query.exclude_reference) candidates.push_back(reference);
    }
    judge_matches_by_truth(model, query.camera, image.cam_from_world, result.references,
                           options.localize.max_epipolar_error_px, &evaluated.details);
    if (const auto nearest = nearest_reference(image.cam_from_world, candidates, result.retrieved)) {
      evaluated.details["nearest_reference"] = nearest->name;
      evaluated.details["nearest_reference_rank"] = nearest->rank;
    }
    if (result.localized && result.uncertainty) {
      evaluated.details["uncertainty_error"] =
          uncertainty_error_json(*result.uncertainty, result.cam_from_world, image.cam_from_world);
    }
    if (result.rejected_cam_from_world) {
      const QueryOutcome rejected =
          make_outcome(image.name, &*result.rejected_cam_from_world, image.cam_from_world, result.timings.total_ms);
      evaluated.details["rejected_pose_error"] = {{"position_error_m", rejected.position_error_m},
                                                  {"orientation_error_deg", rejected.orientation_error_deg}};
    }
    if (result.unrefined_cam_from_world) {
      const QueryOutcome before =
          make_outcome(image.name, &*result.unrefined_cam_from_world, image.cam_from_world, result.timings.total_ms);
      evaluated.details["unrefined_error"] = {{"position_error_m", before.position_error_m},
                                              {"orientation_error_deg", before.orientation_error_deg}};
    }
    std::lock_guard lock(progress_mutex);
    ++done;
    if (progress.queries) progress.queries(done, selected.size());
  });

  {
    MapDatabase map = MapDatabase::open(map_path);
    const MapDatabase::Sizes sizes = map.sizes();
    const double per = 1.0 / static_cast<double>(std::max<int64_t>(1, map.count_references()));
    output.map_bytes_per_reference = {{"images", sizes.images * per},
                                      {"features", sizes.features * per},
                                      {"labels", sizes.labels * per},
                                      {"retrieval", sizes.blobs * per}};
  }
  std::vector<ReportFigure> figures;
  if (options.report_examples > 0) {
    MapDatabase map = MapDatabase::open(map_path);
    for (size_t i = 0; i < results.size() && static_cast<int>(figures.size()) < options.report_examples; ++i) {
      const LocalizationResult& result = results[i];
      if (result.references.empty()) continue;
      const auto best = std::max_element(result.references.begin(), result.references.end(),
                                         [](const auto& a, const auto& b) { return a.inliers < b.inliers; });
      const auto reference = map.read_reference(best->name, /*with_image=*/true);
      if (!reference) continue;
      const cv::Mat reference_image = decode_image(reference->image, {}, reference->name);
      figures.push_back({fmt::format("{}: obfuscated query (left) and reference {} (right), {} of {} matches inliers",
                                     selected[i], best->name, best->inliers, best->matches),
                         draw_inlier_matches(result.obfuscated_query, reference_image, *best, 1200)});
    }
  }
  write_evaluation_folder(out_dir, output, figures);
  return output;
}

void write_evaluation_folder(const fs::path& out_dir, const EvaluationOutput& output,
                             const std::vector<ReportFigure>& figures) {
  std::vector<std::string> owned = evaluation_file_names();
  owned.push_back("report.html");
  // One swap for the whole set, so a run killed while writing never leaves a mix of two runs.
  replace_folder_atomic(out_dir, owned, [&](const fs::path& staging) {
    write_evaluation(staging, output);
    write_evaluation_report(staging, output, figures);
  });
}

void write_evaluation_report(const fs::path& out_dir, const EvaluationOutput& output,
                             const std::vector<ReportFigure>& figures) {
  ReportInput input;
  const nlohmann::json& config = output.config;
  const std::string scheme = config.contains("obfuscation") ? config["obfuscation"].value("method", "?") : "?";
  const std::string solver = config.contains("localize") ? config["localize"].value("solver", "?") : "?";
  input.title = fmt::format("Obscura evaluation: {} map, {} solver", scheme, solver);
  input.config = config;
  input.summary = output.summary();
  for (const EvaluatedQuery& query : output.queries) {
    input.outcomes.push_back(query.outcome);
    input.reasons.push_back(query.reason);
  }
  input.figures = figures;
  const nlohmann::json refinement = refinement_summary(output);
  if (!refinement.is_null()) input.tables.push_back(refinement_table(refinement));
  if (auto table = retrieval_table(retrieval_json(output))) input.tables.push_back(std::move(*table));
  if (auto table = matching_table(matching_json(output))) input.tables.push_back(std::move(*table));
  if (auto table = uncertainty_table(uncertainty_json(output))) input.tables.push_back(std::move(*table));
  if (auto table = bandwidth_table(bandwidth_json(output))) input.tables.push_back(std::move(*table));
  const ConfidenceCurve confidence = confidence_curve_of(output);
  if (!confidence.kept_share.empty() && !confidence.thresholds.empty()) {
    const std::vector<double> top80 = recall_of_most_confident(confidence, 0.8);
    input.charts.push_back(
        {"Confidence", confidence_curve_svg(confidence),
         fmt::format("Recall among the queries kept when they are ordered by the pose confidence (most confident "
                     "first). The 80 % most confident: recall {:.3f} at ({:g} m, {:g} deg), against {:.3f} over all.",
                     top80[0], confidence.thresholds[0].position_m, confidence.thresholds[0].orientation_deg,
                     recall_of_most_confident(confidence, 1.0)[0])});
  }
  if (const nlohmann::json timings = stage_timings_json(output); !timings.is_null()) {
    ReportTable table;
    table.title = fmt::format("Where a query's time went: median per stage over {} queries", timings["queries"].get<int>());
    table.header = {"stage", "median (ms)"};
    for (const auto& [stage, ms] : timings["median_ms"].items()) table.rows.push_back({stage, fmt::format("{:.0f}", ms.get<double>())});
    input.tables.push_back(std::move(table));
  }
  write_file_atomic(out_dir / "report.html", render_report_html(input));
}

}  // namespace obscura
