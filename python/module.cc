// `import obscura`: the library's cameras, solvers, estimators, obfuscation, features,
// maps and localization for Python. A thin layer: every function calls the C++ function
// of the same name; NumPy arrays in and out, world-to-camera poses, COLMAP pixels.

#include <opencv2/core.hpp>
#include <pybind11/pybind11.h>

#include "bindings.h"
#include "obscura/util/error.h"

namespace py = pybind11;

PYBIND11_MODULE(obscura, m) {
  m.doc() =
      "Obscura: privacy-preserving structureless visual localization.\n\n"
      "Poses are world-to-camera (Rigid3d: x_cam = R x_world + t, quaternions w, x, y, z as in COLMAP);\n"
      "pixels follow COLMAP's convention (the centre of the top-left pixel is (0.5, 0.5)); images are\n"
      "uint8 NumPy arrays in OpenCV's BGR order. Errors raise obscura.Error with the library's message,\n"
      "TypeError for a wrong dtype and ValueError for a wrong shape.";
  m.attr("__version__") = OBSCURA_VERSION;

  static py::exception<obscura::Error> error(m, "Error", PyExc_RuntimeError);
  error.doc() = "Raised for bad input or an environment problem; the message names the file or field.";
  py::register_exception_translator([](std::exception_ptr thrown) {
    try {
      if (thrown) std::rethrow_exception(thrown);
    } catch (const obscura::Error& e) {
      error(e.what());
    } catch (const cv::Exception& e) {
      error(("OpenCV error: " + e.msg).c_str());
    }
  });

  obscura::python::bind_geometry(m);
  obscura::python::bind_solvers(m);
  obscura::python::bind_estimators(m);
  obscura::python::bind_images(m);
  obscura::python::bind_obfuscation(m);
  obscura::python::bind_features(m);
  obscura::python::bind_privacy(m);
  obscura::python::bind_localization(m);
}
