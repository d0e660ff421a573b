// Obfuscation: every method of the paper, the method list, and one call per image.

#include <filesystem>
#include <memory>

#include <pybind11/stl.h>

#include "bindings.h"
#include "conversions.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/util/resources.h"

namespace obscura::python {

namespace {

std::vector<std::string> param_names(const std::string& method) {
  for (const MethodInfo& info : list_methods()) {
    if (info.name != method) continue;
    std::vector<std::string> names;
    for (const ParamInfo& param : info.params) names.push_back(param.name);
    return names;
  }
  return {};  // an unknown method: resolve_scheme names the accepted ones
}

// "segment" or "segment(render=borders)" plus keyword parameters (text_filter=True).
ObfuscationScheme scheme_from(const std::string& method, const py::kwargs& kwargs) {
  ObfuscationScheme scheme = ObfuscationScheme::parse(method);
  const Params extra = params_from_kwargs(kwargs, param_names(scheme.method));
  for (const auto& [key, value] : extra.values()) scheme.params.set(key, value);
  return scheme;
}

// A constructed method (models loaded once) for many images.
struct PyObfuscator {
  std::unique_ptr<Obfuscator> obfuscator;
  std::filesystem::path models;

  ObfuscatedImage apply(const py::handle& image, uint64_t seed, const std::string& name) const {
    py::array holder;
    const cv::Mat mat = image_from_array(image, "image", &holder);
    py::gil_scoped_release release;
    return obfuscator->apply(mat, ObfuscationContext{models, seed, name});
  }
};

PyObfuscator make_py_obfuscator(const std::string& method, const std::optional<std::string>& models_dir_override,
                                const py::kwargs& kwargs) {
  const ObfuscationScheme scheme = scheme_from(method, kwargs);
  PyObfuscator result;
  result.models = models_dir(models_dir_override.value_or(""));
  py::gil_scoped_release release;
  result.obfuscator = make_obfuscator(scheme, result.models);
  return result;
}

py::dict method_dict(const MethodInfo& info) {
  py::list params;
  for (const ParamInfo& param : info.params) {
    params.append(py::dict(py::arg("name") = param.name, py::arg("default") = param.default_value,
                           py::arg("description") = param.description));
  }
  return py::dict(py::arg("name") = info.name, py::arg("description") = info.description,
                  py::arg("privacy") = std::string(privacy_level_name(info.privacy)), py::arg("params") = params,
                  py::arg("models") = info.models, py::arg("notes") = info.notes);
}

constexpr const char* kParamsDoc =
    "Parameters come as keywords (render=\"borders\", text_filter=True: '_' may stand for '-', booleans\n"
    "become 1 / 0) or in the method string (\"segment(render=borders,text-filter=1)\"); see list_methods().\n"
    "models_dir: where the ONNX models are (default $OBSCURA_MODELS, else ../shared/models, else ./models).";

}  // namespace

void bind_obfuscation(py::module_& m) {
  m.def(
      "list_methods",
      [] {
        py::list methods;
        for (const MethodInfo& info : list_methods()) methods.append(method_dict(info));
        return methods;
      },
      "Every obfuscation method in CLI order: dicts with name, description, privacy (\"none\", \"partial\",\n"
      "\"whole-image\"), params (name, default, description), models and notes.");

  py::class_<ObfuscatedImage>(m, "ObfuscatedImage", "One obfuscated image and what the method knows about it.")
      .def_property_readonly("image", [](const ObfuscatedImage& r) { return mat_to_array(r.image); },
                             "uint8 (H, W) for two-valued outputs, else (H, W, 3) BGR; the input's size.")
      .def_property_readonly(
          "labels", [](const ObfuscatedImage& r) -> py::object {
            if (r.labels.empty()) return py::none();
            return mat_to_array(r.labels);
          },
          "int32 (H, W) segment ids for segment / labels methods, else None.")
      .def_property_readonly(
          "mask", [](const ObfuscatedImage& r) -> py::object {
            if (r.mask.empty()) return py::none();
            return mat_to_array(r.mask);
          },
          "uint8 (H, W), 255 where the method removed content on purpose (anonymize's regions, the text\n"
          "filter's text regions), else None.")
      .def_readonly("two_valued", &ObfuscatedImage::two_valued, "Every pixel is 0 or 255.")
      .def_property_readonly(
          "auto_format", [](const ObfuscatedImage& r) { return std::string(image_format_name(auto_image_format(r))); },
          "How `obscura obfuscate --format auto` stores it: \"bilevel-png\", \"png\" or \"jpg\".");

  py::class_<PyObfuscator>(m, "Obfuscator",
                           "One obfuscation method with fixed parameters; models load once, so it suits many images.\n"
                           "Calls release the GIL and may run from several threads at once.")
      .def(py::init(&make_py_obfuscator), py::arg("method"), py::kw_only(), py::arg("models_dir") = py::none(),
           (std::string("Obfuscator(method, models_dir=None, **params). ") + kParamsDoc).c_str())
      .def_property_readonly("scheme", [](const PyObfuscator& o) { return o.obfuscator->scheme().to_string(); },
                             "The resolved scheme, every default written out, e.g. \"segment(granularity=fine,...)\".")
      .def("apply", &PyObfuscator::apply, py::arg("image"), py::kw_only(), py::arg("seed") = 0, py::arg("name") = "",
           "Obfuscates a uint8 image (grey, BGR or BGRA) -> ObfuscatedImage. seed and the image's name (its path\n"
           "relative to the input folder, as the CLI names it) seed random colours: pass both to repeat the CLI.")
      .def(
          "__call__",
          [](const PyObfuscator& o, const py::handle& image, uint64_t seed, const std::string& name) {
            return mat_to_array(o.apply(image, seed, name).image);
          },
          py::arg("image"), py::kw_only(), py::arg("seed") = 0, py::arg("name") = "",
          "apply(...).image: the obfuscated image as an ndarray.")
      .def("__repr__", [](const PyObfuscator& o) { return "Obfuscator(" + o.obfuscator->scheme().to_string() + ")"; });

  m.def(
      "obfuscate",
      [](const py::handle& image, const std::string& method, uint64_t seed, const std::string& name,
         const std::optional<std::string>& models_dir_override, const py::kwargs& kwargs) {
        const PyObfuscator obfuscator = make_py_obfuscator(method, models_dir_override, kwargs);
        return mat_to_array(obfuscator.apply(image, seed, name).image);
      },
      py::arg("image"), py::arg("method"), py::kw_only(), py::arg("seed") = 0, py::arg("name") = "",
      py::arg("models_dir") = py::none(),
      (std::string("obfuscate(image, method, seed=0, name=\"\", models_dir=None, **params) -> ndarray: the image as\n"
                   "`obscura obfuscate` makes it (uint8 (H, W) for two-valued outputs, else (H, W, 3) BGR). ") +
       kParamsDoc)
          .c_str());

  m.def(
      "resolve_scheme",
      [](const std::string& method, const py::kwargs& kwargs) { return resolve_scheme(scheme_from(method, kwargs)).to_string(); },
      py::arg("method"), "The scheme with every default written out (validates names and values; loads nothing).");
}

}  // namespace obscura::python
