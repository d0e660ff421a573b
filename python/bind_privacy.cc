// privacy_report: what each obfuscation leaks, measured on a folder of photos.

#include <filesystem>

#include <pybind11/stl.h>

#include "bindings.h"
#include "obscura/obfuscation/obfuscator.h"
#include "obscura/privacy/privacy_report.h"
#include "obscura/util/resources.h"
#include "progress_callback.h"

namespace obscura::python {

namespace py = pybind11;
namespace fs = std::filesystem;

void bind_privacy(py::module_& m) {
  m.def(
      "privacy_report",
      [](const std::string& images, const std::string& out, const std::optional<std::vector<std::string>>& methods,
         const std::optional<std::string>& label_maps, uint64_t seed, int jobs, int max_side, int max_images, int words,
         const std::optional<std::string>& models_dir_override, const py::object& progress) {
        // Label maps for labels schemes: the caller's, or segmentations made under `out`.
        const fs::path labels_dir = label_maps ? fs::path(*label_maps) : fs::path(out) / "label-maps";
        PrivacyReportOptions options;
        options.models_dir = models_dir(models_dir_override.value_or(""));
        options.seed = seed;
        options.max_side = max_side;
        options.words.words = words;
        options.jobs = jobs;
        if (!label_maps) options.generated_labels_dir = labels_dir;
        if (!methods) {
          options.schemes = default_privacy_schemes(labels_dir);
        } else {
          for (const std::string& text : *methods) {
            ObfuscationScheme scheme = ObfuscationScheme::parse(text);
            if (scheme.method == "labels" && !scheme.params.has("dir")) scheme.params.set("dir", labels_dir.string());
            resolve_scheme(scheme);
            options.schemes.push_back(scheme);
          }
        }
        options.check();
        const std::vector<PrivacyInput> inputs = list_privacy_inputs(images, max_images);
        ProgressForwarder forward(progress);
        std::string json;
        {
          py::gil_scoped_release release;
          const PrivacyReport report = measure_privacy(inputs, options, forward.function());
          write_privacy_report(report, out);
          json = report.to_json().dump();
        }
        forward.rethrow();
        return py::module_::import("json").attr("loads")(json);
      },
      py::arg("images"), py::arg("out"), py::kw_only(), py::arg("methods") = py::none(),
      py::arg("label_maps") = py::none(), py::arg("seed") = 0, py::arg("jobs") = 1, py::arg("max_side") = 1024,
      py::arg("max_images") = 0, py::arg("words") = 12, py::arg("models_dir") = py::none(),
      py::arg("progress") = py::none(),
      "What each obfuscation leaks, as `obscura privacy-report`: words drawn on every photo of the folder\n"
      "`images` are read back by OCR, persons / vehicles / faces looked for, blur and pixelization inverted.\n"
      "Writes out/privacy.json and out/privacy.html and returns the report as a dict. methods: scheme strings\n"
      "(default: every method at the paper's settings); progress(done, total) is called per image-scheme pair.\n"
      "Releases the GIL.");
}

}  // namespace obscura::python
