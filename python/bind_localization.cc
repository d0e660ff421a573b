// Maps and localization. Deliberately thin: a few keyword options of LocalizeOptions and
// of the map builder's configuration.

#include <filesystem>
#include <memory>

#include <pybind11/stl.h>

#include "bindings.h"
#include "conversions.h"
#include "obscura/eval/map_matchability.h"
#include "obscura/localization/localizer.h"
#include "obscura/map/map_builder.h"
#include "obscura/util/resources.h"
#include "progress_callback.h"

namespace obscura::python {

namespace {

namespace fs = std::filesystem;

py::dict timings_dict(const StageTimings& t) {
  return py::dict(py::arg("obfuscate_ms") = t.obfuscate_ms, py::arg("descriptor_ms") = t.descriptor_ms,
                  py::arg("extract_ms") = t.extract_ms,
                  py::arg("retrieve_ms") = t.retrieve_ms, py::arg("match_ms") = t.match_ms,
                  py::arg("rerank_ms") = t.rerank_ms, py::arg("pose_ms") = t.pose_ms,
                  py::arg("total_ms") = t.total_ms);
}

// Inlier correspondences as an (N, 4) array of [query x, query y, reference x, reference y].
py::array_t<double> inlier_matches_array(const ReferenceOutcome& reference) {
  py::array_t<double> array({static_cast<py::ssize_t>(reference.inlier_matches.size()), static_cast<py::ssize_t>(4)});
  auto out = array.mutable_unchecked<2>();
  for (size_t i = 0; i < reference.inlier_matches.size(); ++i) {
    const auto& [query, ref] = reference.inlier_matches[i];
    out(i, 0) = query.x();
    out(i, 1) = query.y();
    out(i, 2) = ref.x();
    out(i, 3) = ref.y();
  }
  return array;
}

struct PyLocalizer {
  std::unique_ptr<Localizer> localizer;
};

PyLocalizer open_localizer(const std::string& map_path, const std::optional<std::string>& models_dir_override) {
  LocalizerSetup setup;
  setup.models_dir = models_dir(models_dir_override.value_or(""));
  py::gil_scoped_release release;
  return PyLocalizer{std::make_unique<Localizer>(map_path, setup)};
}

}  // namespace

void bind_localization(py::module_& m) {
  py::class_<ReferenceOutcome>(m, "ReferenceOutcome", "One reference image used for a query.")
      .def_readonly("name", &ReferenceOutcome::name)
      .def_readonly("retrieval_score", &ReferenceOutcome::retrieval_score)
      .def_readonly("matches", &ReferenceOutcome::matches, "Matches with the query.")
      .def_readonly("inliers", &ReferenceOutcome::inliers, "Of those, inliers of the pose.")
      .def_property_readonly("inlier_matches", &inlier_matches_array,
                             "(N, 4) [query x, query y, reference x, reference y] inlier pixels (COLMAP convention).")
      .def("__repr__", [](const ReferenceOutcome& r) {
        return "ReferenceOutcome(" + r.name + ", matches=" + std::to_string(r.matches) +
               ", inliers=" + std::to_string(r.inliers) + ")";
      });

  py::class_<PoseUncertainty>(m, "PoseUncertainty",
                              "The pose's covariance from the points it was estimated from (docs/accuracy.md).")
      .def_property_readonly("covariance", [](const PoseUncertainty& u) { return to_array(Eigen::MatrixXd(u.covariance)); },
                             "(6, 6) over (omega, c): the rotation perturbed as R <- exp([omega]x) R (radians), "
                             "the camera centre c in map units.")
      .def_property_readonly("position_sigma", &PoseUncertainty::position_sigma,
                             "Standard deviation of the centre along its least determined direction (map units).")
      .def_property_readonly("orientation_sigma_deg", &PoseUncertainty::orientation_sigma_deg,
                             "Standard deviation of the rotation about its least determined axis (degrees).")
      .def_property_readonly("least_determined_direction",
                             [](const PoseUncertainty& u) { return to_array(Eigen::VectorXd(u.least_determined_direction())); },
                             "(3,) unit direction in map coordinates.")
      .def_readonly("pixel_sigma", &PoseUncertainty::pixel_sigma, "Keypoint noise estimated from the residuals.")
      .def_readonly("num_points", &PoseUncertainty::num_points, "The points it rests on.");

  py::class_<LocalizationResult>(m, "LocalizationResult", "The outcome of Localizer.localize.")
      .def_readonly("localized", &LocalizationResult::localized)
      .def_readonly("reason", &LocalizationResult::reason, "Why not, when not localized.")
      .def_readonly("cam_from_world", &LocalizationResult::cam_from_world, "The query's world-to-camera pose.")
      .def_property_readonly("pose", [](const LocalizationResult& r) { return r.cam_from_world; },
                             "Alias of cam_from_world.")
      .def_readonly("num_inliers", &LocalizationResult::num_inliers)
      .def_property_readonly("solver", [](const LocalizationResult& r) { return pose_solver_name(r.solver); },
                             "The solver that gave the pose: \"e5p1\" or \"lt\".")
      .def_readonly("confidence", &LocalizationResult::confidence,
                    "In [0, 1]: track agreement x support x reference spread (docs/accuracy.md); 0 when not "
                    "localized.")
      .def_readonly("uncertainty", &LocalizationResult::uncertainty,
                    "PoseUncertainty of a localized pose, or None (no points, or a segment refinement moved it).")
      .def_property_readonly(
          "joint_refinement",
          [](const LocalizationResult& r) -> py::object {
            if (!r.joint_refinement) return py::none();
            py::dict used;
            used["points"] = r.joint_refinement->points;
            used["matches"] = r.joint_refinement->matches;
            return used;
          },
          "{'points', 'matches'} the final pose was refined on, or None (--joint-refinement false, or no points).")
      .def_readonly("fallback", &LocalizationResult::solver_fallback,
                    "e5p1+lt: why E5+1's pose was rejected when LT gave the pose; empty otherwise.")
      .def_readonly("references", &LocalizationResult::references, "The references matched, best first.")
      .def_readonly("retrieved", &LocalizationResult::retrieved, "Every reference retrieved, best first.")
      .def_property_readonly("timings", [](const LocalizationResult& r) { return timings_dict(r.timings); },
                             "Milliseconds per stage: obfuscate, extract, retrieve, match, rerank, pose, total.")
      .def_property_readonly("obfuscated_query", [](const LocalizationResult& r) { return mat_to_array(r.obfuscated_query); },
                             "The image the query was matched as (what a client sends).")
      .def("__bool__", [](const LocalizationResult& r) { return r.localized; })
      .def("__repr__", [](const LocalizationResult& r) {
        return r.localized ? "LocalizationResult(localized=True, num_inliers=" + std::to_string(r.num_inliers) + ")"
                           : "LocalizationResult(localized=False, reason='" + r.reason + "')";
      });

  py::class_<PyLocalizer>(m, "Localizer", "A loaded map ready to localize queries (localize releases the GIL).")
      .def(py::init(&open_localizer), py::arg("map_path"), py::kw_only(), py::arg("models_dir") = py::none(),
           "Localizer(map_path, models_dir=None): opens a map built by Map.build or `obscura map build`.")
      .def(
          "localize",
          [](const PyLocalizer& self, const py::handle& image, const Camera& camera, const std::string& solver,
             int top_k, uint64_t seed, const std::string& name, bool already_obfuscated, uint64_t obfuscation_seed,
             const std::string& exclude_reference) {
            py::array holder;
            QueryInput query;
            query.name = name;
            query.image = image_from_array(image, "image", &holder);
            query.already_obfuscated = already_obfuscated;
            query.camera = camera;
            query.seed = obfuscation_seed;
            query.exclude_reference = exclude_reference;
            LocalizeOptions options;
            options.solver = parse_pose_solver(solver);
            options.top_k = top_k;
            options.ransac.seed = seed;
            options.check();
            py::gil_scoped_release release;
            return self.localizer->localize(query, options);
          },
          py::arg("image"), py::arg("camera"), py::kw_only(), py::arg("solver") = pose_solver_name(LocalizeOptions().solver),
          py::arg("top_k") = LocalizeOptions().top_k, py::arg("seed") = LocalizeOptions().ransac.seed,
          py::arg("name") = "query", py::arg("already_obfuscated") = false, py::arg("obfuscation_seed") = 0,
          py::arg("exclude_reference") = "",
          "Localizes one query photo (uint8 BGR or grey) with intrinsics `camera`, as `obscura localize`:\n"
          "obfuscated with the map's scheme, retrieved, matched, posed. solver \"e5p1\", \"lt\" or \"e5p1+lt\"\n"
          "(E5+1, LT where E5+1's pose is rejected; result.solver says which gave the pose); top_k\n"
          "references; seed of RANSAC; name (the CLI uses the file name) and obfuscation_seed seed random\n"
          "colours. Every other setting is the CLI's default. Returns a LocalizationResult.")
      .def_property_readonly("num_references", [](const PyLocalizer& self) { return self.localizer->num_references(); })
      .def_property_readonly("map_scheme", [](const PyLocalizer& self) { return self.localizer->map_scheme().to_string(); },
                             "How the map's references were obfuscated.");

  struct Map {};
  py::class_<Map>(m, "Map", "Maps: posed obfuscated reference images with cached features (SQLite).")
      .def_static(
          "build",
          [](const std::string& images, const std::string& model, const std::string& out,
             const std::string& obfuscation, const std::string& features, const std::string& retrieval, uint64_t seed,
             int jobs, const std::vector<std::string>& exclude, const std::optional<std::string>& models_dir_override,
             const py::object& progress) {
            MapBuildOptions options;
            options.images_dir = images;
            options.model_dir = model;
            options.obfuscation = ObfuscationScheme::parse(obfuscation);
            options.features.extractor = features;
            options.retrieval.method = parse_retrieval_method(retrieval, "retrieval");
            options.retrieval.extractor_params = retrieval_extractor_defaults(options.obfuscation.method);
            options.seed = seed;
            options.jobs = jobs;
            options.exclude = exclude;
            options.models_dir = models_dir(models_dir_override.value_or(""));
            ProgressForwarder forward(progress);
            MapBuildSummary summary;
            {
              py::gil_scoped_release release;
              summary = build_map(options, out, forward.function());
            }
            forward.rethrow();
            return py::dict(py::arg("references") = summary.references, py::arg("added") = summary.added,
                            py::arg("resumed") = summary.resumed, py::arg("complete") = summary.complete,
                            py::arg("added_with_hidden") = summary.added_with_hidden,
                            py::arg("added_mean_hidden_share") = summary.added_mean_hidden_share);
          },
          py::arg("images"), py::arg("model"), py::arg("out"), py::kw_only(), py::arg("obfuscation") = "original",
          py::arg("features") = "sift", py::arg("retrieval") = "vlad", py::arg("seed") = 0, py::arg("jobs") = 1,
          py::arg("exclude") = std::vector<std::string>{}, py::arg("models_dir") = py::none(),
          py::arg("progress") = py::none(),
          "Map.build(images, model, out, obfuscation=\"original\", features=\"sift\", retrieval=\"vlad\", seed=0,\n"
          "jobs=1, exclude=[], models_dir=None, progress=None) -> {references, added, resumed, complete,\n"
          "added_with_hidden, added_mean_hidden_share (content the text filter or anonymize removed)}: as\n"
          "`obscura map build`: obfuscates the photos of COLMAP model `model` (scheme string, e.g.\n"
          "\"segment(render=borders)\"), stores them with poses and features in the map file `out`; `exclude`\n"
          "names images left out (held-out queries); retrieval \"vlad\" or \"none\". Releases the GIL.")
      .def_static(
          "check",
          [](const std::string& map_path, int neighbours, int threads, const std::optional<std::string>& models_dir_override,
             const py::object& progress) {
            MapMatchabilityOptions options;
            options.neighbours = neighbours;
            options.threads = threads;
            options.check();
            ProgressForwarder forward(progress);
            std::string json;
            {
              py::gil_scoped_release release;
              const LoadedMap map(map_path, models_dir(models_dir_override.value_or("")));
              json = map_matchability_json(map_matchability(map, LocalizeOptions{}, options, forward.function())).dump();
            }
            forward.rethrow();
            return py::module_::import("json").attr("loads")(json);
          },
          py::arg("map_path"), py::kw_only(), py::arg("neighbours") = MapMatchabilityOptions().neighbours,
          py::arg("threads") = MapMatchabilityOptions().threads, py::arg("models_dir") = py::none(),
          py::arg("progress") = py::none(),
          "Map.check(map_path, neighbours=3, threads=1, models_dir=None, progress=None) -> dict: as\n"
          "`obscura map check --json`: every reference matched with its nearest references, the matches judged\n"
          "by their known poses; \"unmatchable\" names the references where a query would be a matching\n"
          "failure. Releases the GIL.");
}

}  // namespace obscura::python
