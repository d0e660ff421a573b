#pragma once

// One function per part of the library, each adding its classes and functions to the
// module (module.cc calls them in order: later parts use earlier parts' classes).

#include <pybind11/pybind11.h>

namespace obscura::python {

void bind_geometry(pybind11::module_& m);
void bind_solvers(pybind11::module_& m);
void bind_estimators(pybind11::module_& m);
void bind_images(pybind11::module_& m);
void bind_obfuscation(pybind11::module_& m);
void bind_features(pybind11::module_& m);
void bind_privacy(pybind11::module_& m);
void bind_localization(pybind11::module_& m);

}  // namespace obscura::python
