# `import obscura`: one pybind11 extension, a thin layer over the library.
file(GLOB OBSCURA_PYTHON_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cc")
# NO_EXTRAS: no LTO, so the module links in seconds against the static library.
pybind11_add_module(obscura_python NO_EXTRAS ${OBSCURA_PYTHON_SOURCES})
set_target_properties(obscura_python PROPERTIES OUTPUT_NAME obscura
                      LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_BINARY_DIR}")
target_link_libraries(obscura_python PRIVATE obscura Python3::NumPy)

if(OBSCURA_BUILD_TESTS)
  # The pytest suite (python/tests) runs as one CTest test with the interpreter the module
  # was built for; tests needing ../shared skip with a message when it is absent.
  execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import pytest" RESULT_VARIABLE pytest_missing
                  OUTPUT_QUIET ERROR_QUIET)
  if(pytest_missing)
    message(STATUS "pytest not found for ${Python3_EXECUTABLE} (python3-pytest): the Python tests are not added")
  else()
    add_test(NAME python_module
             COMMAND "${Python3_EXECUTABLE}" -m pytest -q -p no:cacheprovider "${CMAKE_CURRENT_SOURCE_DIR}/tests"
             WORKING_DIRECTORY "${PROJECT_SOURCE_DIR}")
    set(python_test_environment "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};OBSCURA_CLI=$<TARGET_FILE:obscura_cli>")
    if(CMAKE_BUILD_TYPE STREQUAL "Sanitize")
      # Python itself is not instrumented, so a sanitizer build's module needs the ASan
      # runtime loaded first, and libstdc++ with it (ASan finds the real __cxa_throw only in
      # libraries loaded at start); what Python keeps allocated at exit is not Obscura's leak.
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libasan.so
                      OUTPUT_VARIABLE asan_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
      execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=libstdc++.so
                      OUTPUT_VARIABLE cxx_runtime OUTPUT_STRIP_TRAILING_WHITESPACE)
      list(APPEND python_test_environment "LD_PRELOAD=${asan_runtime} ${cxx_runtime}"
           "ASAN_OPTIONS=detect_leaks=0:halt_on_error=1")
    endif()
    set_tests_properties(python_module PROPERTIES
      LABELS python TIMEOUT 900
      ENVIRONMENT "${python_test_environment}")
  endif()
endif()
