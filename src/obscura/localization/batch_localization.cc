#include "obscura/localization/batch_localization.h"

#include <mutex>

#include "obscura/io/image_codec.h"
#include "obscura/io/pose_file.h"
#include "obscura/localization/localization_json.h"
#include "obscura/util/error.h"
#include "obscura/util/parallel.h"
#include "obscura/util/random.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

LocalizationResult localize_listed(const Localizer& localizer, const QueryImports& imports,
                                   const ListedQuery& listed, const BatchLocalizationOptions& options) {
  QueryInput query;
  query.name = listed.name;
  query.camera = listed.camera;
  query.already_obfuscated = options.already_obfuscated;
  query.seed = options.seed;
  LocalizeOptions localize = options.localize;
  localize.ransac.seed = image_seed(options.localize.ransac.seed, listed.name);
  // One query's unreadable image or wrong intrinsics must not stop the others.
  try {
    query.image = read_image(options.images_dir / listed.name);
    imports.add_to(&query, localize);
    LocalizationResult result = localizer.localize(query, localize);
    // A batch keeps every result: not the image, nor every match's pixels (up to 330 kB a
    // query at 10 references), which only a judge holding the true poses reads.
    result.obfuscated_query.release();
    for (ReferenceOutcome& reference : result.references) InlierMatches().swap(reference.matched_points);
    return result;
  } catch (const Error& error) {
    LocalizationResult result;
    result.reason = error.what();
    return result;
  }
}

}  // namespace

FallbackPose parse_fallback_pose(const std::string& name, const std::string& field) {
  if (name == "none") return FallbackPose::kNone;
  if (name == "top-reference") return FallbackPose::kTopReference;
  fail("{}: expected none or top-reference, got '{}'", field, name);
}

void BatchLocalizationOptions::check() const {
  if (jobs < 1) fail("jobs: expected at least 1, got {}", jobs);
  imports.check();
  if (!fs::is_directory(images_dir)) fail("images_dir: {} is not a folder of query images", images_dir.string());
  localize.check();
}

void check_batch_queries(const std::vector<ListedQuery>& queries, const BatchLocalizationOptions& options) {
  options.check();
  for (const ListedQuery& query : queries) {
    if (!fs::is_regular_file(options.images_dir / query.name)) {
      fail("query list line {}: no image {} in {}", query.line, query.name, options.images_dir.string());
    }
  }
}

std::vector<BatchQueryResult> localize_batch(const Localizer& localizer, const std::vector<ListedQuery>& queries,
                                             const BatchLocalizationOptions& options, const BatchProgress& progress) {
  check_batch_queries(queries, options);
  const QueryImports imports(options.imports, localizer);
  for (const ListedQuery& query : queries) imports.check_query(query.name);
  std::vector<BatchQueryResult> results(queries.size());
  std::mutex progress_mutex;
  size_t done = 0;
  if (progress) progress(0, queries.size());
  parallel_for(queries.size(), options.jobs, [&](size_t i) {
    BatchQueryResult& out = results[i];
    out.name = queries[i].name;
    out.result = localize_listed(localizer, imports, queries[i], options);
    if (out.result.localized) {
      out.written_pose = out.result.cam_from_world;
    } else if (options.fallback == FallbackPose::kTopReference && !out.result.retrieved.empty()) {
      out.fallback_reference = out.result.retrieved.front();
      out.written_pose = localizer.reference_pose(out.fallback_reference);
    }
    std::lock_guard lock(progress_mutex);
    ++done;
    if (progress) progress(done, queries.size());
  });
  return results;
}

void write_batch_poses(const fs::path& file, const std::vector<BatchQueryResult>& results) {
  std::vector<NamedPose> poses;
  for (const BatchQueryResult& query : results) {
    if (query.written_pose) poses.push_back({query.name, *query.written_pose});
  }
  write_pose_file(file, poses);
}

nlohmann::json batch_results_to_json(const std::vector<BatchQueryResult>& results) {
  nlohmann::json per_query = nlohmann::json::array();
  int localized = 0, fallback = 0;
  for (const BatchQueryResult& query : results) {
    nlohmann::json json = {{"name", query.name}};
    json.update(localization_result_to_json(query.result));
    if (query.written_pose) json["written_pose"] = pose_to_json(*query.written_pose);
    if (!query.fallback_reference.empty()) json["fallback_reference"] = query.fallback_reference;
    localized += query.result.localized;
    fallback += !query.fallback_reference.empty();
    per_query.push_back(std::move(json));
  }
  return {{"queries", results.size()}, {"localized", localized}, {"fallback", fallback}, {"per_query", per_query}};
}

}  // namespace obscura
