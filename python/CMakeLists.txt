# `import obscura`: one pybind11 extension, a thin layer over the library.
file(GLOB OBSCURA_PYTHON_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cc")
# NO_EXTRAS: no LTO, so the module links in seconds against the static library.
pybind11_add_module(obscura_python NO_EXTRAS ${OBSCURA_PYTHON_SOURCES})
set_target_properties(obscura_python PROPERTIES OUTPUT_NAME obscura
                      LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
target_link_libraries(obscura_python PRIVATE obscura Python3::NumPy)
