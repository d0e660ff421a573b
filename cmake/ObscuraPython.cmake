# The Python module (python/) is built against Debian's interpreter, whose headers and NumPy
# come from Debian packages: a pyenv shim first on PATH must not be picked up.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Interpreter the Python module is built for")
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy QUIET)
if(Python3_FOUND)
  find_package(pybind11 2.10 CONFIG QUIET)
endif()
if(Python3_FOUND AND pybind11_FOUND)
  set(obscura_python_default ON)
else()
  set(obscura_python_default OFF)
endif()
option(OBSCURA_PYTHON "Build the Python module into build/python (needs pybind11-dev, python3-dev, python3-numpy)"
       ${obscura_python_default})
if(OBSCURA_PYTHON AND NOT (Python3_FOUND AND pybind11_FOUND))
  message(FATAL_ERROR "OBSCURA_PYTHON=ON needs pybind11 (pybind11-dev) and Python3 with its headers and NumPy "
                      "(python3-dev, python3-numpy) for ${Python3_EXECUTABLE}")
endif()
