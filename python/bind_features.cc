// Local features, matching, and hloc's HDF5 files.

#include <filesystem>
#include <map>
#include <memory>

#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <fmt/format.h>

#include "bindings.h"
#include "conversions.h"
#include "obscura/features/extractor.h"
#include "obscura/features/matcher.h"
#include "obscura/features/hloc_h5.h"
#include "obscura/util/resources.h"

namespace obscura::python {

namespace {

// The per-keypoint float fields as (N,) arrays.
py::array_t<float> keypoint_field(const Features& f, float Keypoint::*field) {
  py::array_t<float> array(static_cast<py::ssize_t>(f.keypoints.size()));
  float* out = array.mutable_data();
  for (size_t i = 0; i < f.keypoints.size(); ++i) out[i] = f.keypoints[i].*field;
  return array;
}

void set_keypoint_field(Features* f, const py::handle& value, const char* name, float Keypoint::*field) {
  if (value.is_none()) return;
  const std::vector<float> values = float_list(value, name);
  if (values.size() != f->keypoints.size()) {
    throw py::value_error(fmt::format("{}: expected {} values (one per keypoint), got {}", name, f->keypoints.size(),
                                      values.size()));
  }
  for (size_t i = 0; i < values.size(); ++i) f->keypoints[i].*field = values[i];
}

// A uint8 array is binary (Hamming) unless `kind` says "uint8" (byte SIFT, Euclidean).
DescriptorKind descriptor_kind_of(const cv::Mat& descriptors, const std::optional<std::string>& kind) {
  const DescriptorKind by_type = descriptors.type() == CV_8U ? DescriptorKind::kBinary : DescriptorKind::kFloat;
  if (!kind) return by_type;
  for (const DescriptorKind candidate : {DescriptorKind::kFloat, DescriptorKind::kUint8, DescriptorKind::kBinary}) {
    if (*kind == descriptor_kind_name(candidate)) return candidate;
  }
  throw py::value_error(fmt::format("descriptor_kind: expected float, uint8 or binary, got '{}'", *kind));
}

Features make_features(const py::handle& keypoints, const py::handle& descriptors, const py::handle& scores,
                       const py::handle& scales, const py::handle& orientations, const std::string& extractor,
                       const std::optional<std::pair<int, int>>& image_size,
                       const std::optional<std::string>& descriptor_kind) {
  Features features;
  for (const Eigen::Vector2d& xy : rows_of<2>(keypoints, "keypoints")) {
    Keypoint keypoint;
    keypoint.x = static_cast<float>(xy.x());
    keypoint.y = static_cast<float>(xy.y());
    features.keypoints.push_back(keypoint);
  }
  py::array holder;
  features.descriptors = matrix_from_array(descriptors, "descriptors", &holder).clone();
  features.descriptor_kind = descriptor_kind_of(features.descriptors, descriptor_kind);
  set_keypoint_field(&features, scores, "scores", &Keypoint::score);
  set_keypoint_field(&features, scales, "scales", &Keypoint::scale);
  set_keypoint_field(&features, orientations, "orientations", &Keypoint::orientation);
  features.extractor = extractor;
  if (image_size) features.image_size = cv::Size(image_size->first, image_size->second);
  features.check("Features");
  return features;
}

// Matches as (M, 2) int32 [query, reference] indices and (M,) float32 confidences.
py::tuple matches_to_arrays(const std::vector<Match>& matches) {
  py::array_t<int32_t> indices({static_cast<py::ssize_t>(matches.size()), static_cast<py::ssize_t>(2)});
  py::array_t<float> confidences(static_cast<py::ssize_t>(matches.size()));
  auto idx = indices.mutable_unchecked<2>();
  float* conf = confidences.mutable_data();
  for (size_t i = 0; i < matches.size(); ++i) {
    idx(i, 0) = matches[i].query;
    idx(i, 1) = matches[i].reference;
    conf[i] = matches[i].confidence;
  }
  return py::make_tuple(indices, confidences);
}

std::vector<Match> matches_from_arrays(const py::handle& indices, const py::handle& confidences) {
  const auto pairs = float_matrix(indices, "matches", 2);
  const std::vector<float> conf = float_list(confidences, "confidences");
  const auto data = pairs.unchecked<2>();
  if (!conf.empty() && conf.size() != static_cast<size_t>(pairs.shape(0))) {
    throw py::value_error(fmt::format("confidences: expected {} values (one per match), got {}", pairs.shape(0),
                                      conf.size()));
  }
  std::vector<Match> matches(static_cast<size_t>(pairs.shape(0)));
  for (size_t i = 0; i < matches.size(); ++i) {
    matches[i].query = static_cast<int>(data(i, 0));
    matches[i].reference = static_cast<int>(data(i, 1));
    matches[i].confidence = conf.empty() ? 0.0f : conf[i];
  }
  return matches;
}

struct PyExtractor {
  std::unique_ptr<FeatureExtractor> extractor;

  Features extract(const py::handle& image) const {
    py::array holder;
    const cv::Mat mat = image_from_array(image, "image", &holder);
    py::gil_scoped_release release;
    return extractor->extract(mat);
  }
};

PyExtractor make_py_extractor(const std::string& name, const std::optional<std::string>& models_dir_override,
                              const py::kwargs& kwargs) {
  const Params params = params_from_kwargs(kwargs);
  const std::filesystem::path models = models_dir(models_dir_override.value_or(""));
  py::gil_scoped_release release;
  return PyExtractor{make_extractor(name, params, models)};
}

constexpr const char* kExtractorDoc =
    "name: one of extractor_names() (sift, rootsift, akaze, orb, xfeat); keyword options as the CLI's\n"
    "--feature-set (max_keypoints, max_size, even, cells, render, ...); models_dir for learned extractors.";

}  // namespace

void bind_features(py::module_& m) {
  py::class_<Features>(m, "Features", "The local features of one image; keypoints in COLMAP pixels.")
      .def(py::init(&make_features), py::arg("keypoints"), py::arg("descriptors"), py::kw_only(),
           py::arg("scores") = py::none(), py::arg("scales") = py::none(), py::arg("orientations") = py::none(),
           py::arg("extractor") = "hloc", py::arg("image_size") = py::none(), py::arg("descriptor_kind") = py::none(),
           "Features(keypoints (N, 2), descriptors (N, D) float32 or uint8, scores=None, scales=None,\n"
           "orientations=None, extractor=\"hloc\", image_size=(width, height) or None, descriptor_kind=None):\n"
           "features computed elsewhere. descriptor_kind: float (float32), binary (uint8 bit strings, Hamming;\n"
           "the default for uint8) or uint8 (whole numbers 0..255 compared as vectors, as obscura's SIFT).")
      .def_property_readonly(
          "keypoints",
          [](const Features& f) {
            py::array_t<float> array({static_cast<py::ssize_t>(f.keypoints.size()), static_cast<py::ssize_t>(2)});
            auto out = array.mutable_unchecked<2>();
            for (size_t i = 0; i < f.keypoints.size(); ++i) {
              out(i, 0) = f.keypoints[i].x;
              out(i, 1) = f.keypoints[i].y;
            }
            return array;
          },
          "(N, 2) float32 positions, COLMAP convention (top-left pixel centre at (0.5, 0.5)).")
      .def_property_readonly("scores", [](const Features& f) { return keypoint_field(f, &Keypoint::score); },
                             "(N,) detector responses, higher = stronger.")
      .def_property_readonly("scales", [](const Features& f) { return keypoint_field(f, &Keypoint::scale); },
                             "(N,) described neighbourhood diameters in pixels (0: none).")
      .def_property_readonly("orientations",
                             [](const Features& f) { return keypoint_field(f, &Keypoint::orientation); },
                             "(N,) orientations in radians (0: none).")
      .def_property_readonly("descriptors", [](const Features& f) { return mat_to_array(f.descriptors); },
                             "(N, D) float32, or uint8 for binary and byte (SIFT) descriptors.")
      .def_property_readonly("descriptor_kind", [](const Features& f) { return descriptor_kind_name(f.descriptor_kind); },
                             "float, uint8 (SIFT: whole numbers, Euclidean) or binary (Hamming).")
      .def_readonly("extractor", &Features::extractor, "Which extractor made them.")
      .def_property_readonly("image_size",
                             [](const Features& f) { return py::make_tuple(f.image_size.width, f.image_size.height); },
                             "(width, height) of the image the keypoints refer to ((0, 0): unknown).")
      .def("__len__", &Features::size)
      .def("__repr__", [](const Features& f) {
        return fmt::format("Features({} keypoints, {}, {}x{} {})", f.size(), f.extractor, f.descriptors.rows,
                           f.descriptors.cols, descriptor_kind_name(f.descriptor_kind));
      });

  m.def("extractor_names", &extractor_names, "The extractor names extract() accepts.");

  py::class_<PyExtractor>(m, "Extractor", "One feature extractor with fixed options, for many images.")
      .def(py::init(&make_py_extractor), py::arg("name") = "sift", py::kw_only(), py::arg("models_dir") = py::none(),
           (std::string("Extractor(name=\"sift\", models_dir=None, **options). ") + kExtractorDoc).c_str())
      .def("extract", &PyExtractor::extract, py::arg("image"),
           "Features of a uint8 image (grey, BGR or BGRA), strongest first. Releases the GIL.")
      .def_property_readonly("name", [](const PyExtractor& e) { return e.extractor->name(); })
      .def_property_readonly("signature", [](const PyExtractor& e) { return e.extractor->signature(); },
                             "The name with every option in canonical form (what feature caches key on).");

  m.def(
      "extract",
      [](const py::handle& image, const std::string& extractor, const std::optional<std::string>& models_dir_override,
         const py::kwargs& kwargs) { return make_py_extractor(extractor, models_dir_override, kwargs).extract(image); },
      py::arg("image"), py::arg("extractor") = "sift", py::kw_only(), py::arg("models_dir") = py::none(),
      (std::string("extract(image, extractor=\"sift\", models_dir=None, **options) -> Features. ") + kExtractorDoc)
          .c_str());

  m.def(
      "match",
      [](const Features& query, const Features& reference, const py::kwargs& kwargs) {
        const MatcherOptions options =
            MatcherOptions::from_params(params_from_kwargs(kwargs), MatcherOptions::for_extractor(query.extractor));
        options.check();
        std::vector<Match> matches;
        {
          py::gil_scoped_release release;
          matches = match_features(query, reference, options);
        }
        return matches_to_arrays(matches);
      },
      py::arg("query"), py::arg("reference"),
      "Matches two Features of one extractor -> (matches (M, 2) int32 [query, reference] indices, confidences\n"
      "(M,) float32), most confident first. Keyword options as the CLI's matcher settings: ratio, mutual,\n"
      "min_cosine, max_hamming, top_n, search (auto, brute, flann), ...; defaults suit the query's extractor.");

  m.def("list_hloc_features", &list_hloc_features, py::arg("path"),
        "Names of the images in an hloc features.h5 (groups holding keypoints).");
  m.def(
      "read_hloc_features",
      [](const std::string& path, const std::string& image_name, const std::string& extractor) {
        py::gil_scoped_release release;
        return read_hloc_features(path, image_name, extractor);
      },
      py::arg("path"), py::arg("image_name"), py::arg("extractor") = "hloc",
      "Features of one image from an hloc features.h5; keypoints move to COLMAP's convention (+0.5).");
  m.def(
      "write_hloc_features",
      [](const std::string& path, const std::map<std::string, Features>& features) {
        py::gil_scoped_release release;
        write_hloc_features(path, features);
      },
      py::arg("path"), py::arg("features"),
      "Writes {image name: Features} as an hloc features.h5 (keypoints -0.5), atomically.");
  m.def(
      "read_hloc_matches",
      [](const std::string& path, const std::string& name0, const std::string& name1,
         std::optional<size_t> num_keypoints0, std::optional<size_t> num_keypoints1) {
        std::vector<Match> matches;
        {
          py::gil_scoped_release release;
          matches = read_hloc_matches(path, name0, name1, num_keypoints0, num_keypoints1);
        }
        return matches_to_arrays(matches);
      },
      py::arg("path"), py::arg("name0"), py::arg("name1"), py::kw_only(), py::arg("num_keypoints0") = py::none(),
      py::arg("num_keypoints1") = py::none(),
      "The matches of image pair (name0, name1) from an hloc matches.h5 -> (matches (M, 2), confidences (M,));\n"
      "with the keypoint counts given, out-of-range indices are errors.");
  m.def(
      "write_hloc_matches",
      [](const std::string& path, const std::vector<py::tuple>& pairs, const std::string& naming) {
        std::vector<HlocPairMatches> converted;
        for (const py::tuple& pair : pairs) {
          if (pair.size() != 4 && pair.size() != 5) {
            throw py::value_error("pairs: expected (name0, name1, num_keypoints0, matches[, confidences]) tuples");
          }
          converted.push_back({pair[0].cast<std::string>(), pair[1].cast<std::string>(), pair[2].cast<size_t>(),
                               matches_from_arrays(pair[3], pair.size() == 5 ? pair[4] : py::handle(py::none()))});
        }
        if (naming != "nested" && naming != "underscore") {
          throw py::value_error("naming: expected \"nested\" or \"underscore\", got \"" + naming + "\"");
        }
        const HlocPairNaming pair_naming = naming == "nested" ? HlocPairNaming::kNested : HlocPairNaming::kUnderscore;
        py::gil_scoped_release release;
        write_hloc_matches(path, converted, pair_naming);
      },
      py::arg("path"), py::arg("pairs"), py::kw_only(), py::arg("naming") = "nested",
      "Writes hloc matches.h5: pairs is a list of (name0, name1, num_keypoints0, matches (M, 2)[, confidences\n"
      "(M,)]); naming \"nested\" (name0/name1, hloc since 2021) or \"underscore\".");
  m.def(
      "read_hloc_global_descriptors",
      [](const std::string& path) {
        std::map<std::string, Eigen::VectorXf> descriptors;
        {
          py::gil_scoped_release release;
          descriptors = read_hloc_global_descriptors(path);
        }
        py::dict out;
        for (const auto& [name, d] : descriptors) {
          py::array_t<float> array(static_cast<py::ssize_t>(d.size()), d.data());
          out[py::str(name)] = array;
        }
        return out;
      },
      py::arg("path"), "{image name: (D,) float32 global descriptor} from an hloc retrieval file.");
  m.def(
      "write_hloc_global_descriptors",
      [](const std::string& path, const std::map<std::string, py::handle>& descriptors) {
        std::map<std::string, Eigen::VectorXf> converted;
        for (const auto& [name, value] : descriptors) {
          const std::vector<float> d = float_list(value, "descriptors");
          converted[name] = Eigen::Map<const Eigen::VectorXf>(d.data(), static_cast<Eigen::Index>(d.size()));
        }
        py::gil_scoped_release release;
        write_hloc_global_descriptors(path, converted);
      },
      py::arg("path"), py::arg("descriptors"), "Writes {image name: (D,) array} as hloc global descriptors.");
}

}  // namespace obscura::python
