cmake_minimum_required(VERSION 3.22)
project(obscura VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(OBSCURA_BUILD_TESTS "Build the GoogleTest suite" ON)
option(OBSCURA_BUILD_BENCHMARKS "Build the Google Benchmark target" ON)
option(OBSCURA_NATIVE "Tune for the build machine (-march=native)" OFF)
option(OBSCURA_FUZZ "Build only the libFuzzer targets in fuzz/ (needs clang-14 and libfuzzer-14-dev)" OFF)
option(OBSCURA_PARSERS_ONLY "Build only the parsers of untrusted input and their tests (the CI sanitizer subset)" OFF)

# Release builds keep asserts out but keep frame pointers for profiling.
set(CMAKE_CXX_FLAGS_RELEASE "-O3 -DNDEBUG -fno-omit-frame-pointer")
if(OBSCURA_NATIVE)
  add_compile_options(-march=native)
endif()
add_compile_options(-Wall -Wextra -Wno-deprecated-enum-enum-conversion -Wno-deprecated-anon-enum-enum-conversion)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(ObscuraDependencies)
include(ObscuraPython)

# The library: every non-test source under src/obscura, one folder per pipeline stage.
file(GLOB_RECURSE OBSCURA_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/obscura/*.cc")
list(FILTER OBSCURA_SOURCES EXCLUDE REGEX "_test\\.cc$")
list(FILTER OBSCURA_SOURCES EXCLUDE REGEX "/testing/")
if(OBSCURA_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()
if(OBSCURA_PARSERS_ONLY)
  include(ParserSources)
  obscura_files_named(parser_sources ${OBSCURA_PARSER_SOURCE_NAMES})
  obscura_files_named(parser_tests ${OBSCURA_PARSER_TEST_NAMES})
  add_library(obscura_parsers STATIC ${parser_sources})
  target_include_directories(obscura_parsers PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/src")
  target_compile_definitions(obscura_parsers PUBLIC OBSCURA_VERSION="${PROJECT_VERSION}")
  target_link_libraries(obscura_parsers PUBLIC obscura_deps)
  enable_testing()
  include(GoogleTest)
  find_package(GTest REQUIRED)
  add_executable(obscura_parsers_test ${parser_tests} "${CMAKE_CURRENT_SOURCE_DIR}/src/obscura/testing/testing.cc")
  target_compile_definitions(obscura_parsers_test PRIVATE OBSCURA_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
                             OBSCURA_CLI_PATH="")
  target_link_libraries(obscura_parsers_test PRIVATE obscura_parsers GTest::gtest GTest::gtest_main)
  gtest_discover_tests(obscura_parsers_test DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 60 PROPERTIES LABELS parsers TIMEOUT 900)
  return()
endif()
add_library(obscura STATIC ${OBSCURA_SOURCES})
target_include_directories(obscura PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_compile_definitions(obscura PUBLIC OBSCURA_VERSION="${PROJECT_VERSION}")
target_link_libraries(obscura PUBLIC obscura_deps)
if(OBSCURA_PYTHON)
  # The Python extension is a shared object that links the static library.
  set_target_properties(obscura PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()
target_precompile_headers(obscura PRIVATE <Eigen/Core> <Eigen/Geometry> <opencv2/core.hpp>
                          <string> <vector> <map> <optional> <filesystem>)

# The command-line tool.
file(GLOB OBSCURA_APP_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/apps/obscura/*.cc")
list(FILTER OBSCURA_APP_SOURCES EXCLUDE REGEX "_test\\.cc$")
add_executable(obscura_cli ${OBSCURA_APP_SOURCES})
set_target_properties(obscura_cli PROPERTIES OUTPUT_NAME obscura)
target_link_libraries(obscura_cli PRIVATE obscura CLI11::CLI11)

if(OBSCURA_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
  find_package(GTest REQUIRED)
  file(GLOB OBSCURA_TESTING_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/obscura/testing/*.cc")
  list(FILTER OBSCURA_TESTING_SOURCES EXCLUDE REGEX "_test\\.cc$")
  add_library(obscura_testing STATIC ${OBSCURA_TESTING_SOURCES})
  target_link_libraries(obscura_testing PUBLIC obscura GTest::gtest)
  target_compile_definitions(obscura_testing PUBLIC OBSCURA_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

  # One test binary per pipeline stage (its subfolders included), so a stage's tests
  # rebuild and run alone; none of them needs the CLI.
  file(GLOB OBSCURA_MODULE_DIRS LIST_DIRECTORIES true "${CMAKE_CURRENT_SOURCE_DIR}/src/obscura/*")
  foreach(module_dir ${OBSCURA_MODULE_DIRS})
    get_filename_component(module "${module_dir}" NAME)
    file(GLOB_RECURSE module_tests CONFIGURE_DEPENDS "${module_dir}/*_test.cc")
    if(module_tests)
      add_executable(obscura_${module}_test ${module_tests})
      target_link_libraries(obscura_${module}_test PRIVATE obscura_testing GTest::gtest_main)
      gtest_discover_tests(obscura_${module}_test
        DISCOVERY_MODE PRE_TEST
        DISCOVERY_TIMEOUT 60
        PROPERTIES LABELS ${module} TIMEOUT 900)
    endif()
  endforeach()

  # The CLI run as a user would: the only test binary that needs the obscura binary.
  file(GLOB OBSCURA_CLI_TESTS CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/apps/obscura/*_test.cc")
  add_executable(obscura_cli_test ${OBSCURA_CLI_TESTS})
  target_link_libraries(obscura_cli_test PRIVATE obscura_testing GTest::gtest_main)
  target_compile_definitions(obscura_cli_test PRIVATE OBSCURA_CLI_PATH="$<TARGET_FILE:obscura_cli>")
  add_dependencies(obscura_cli_test obscura_cli)
  gtest_discover_tests(obscura_cli_test
    DISCOVERY_MODE PRE_TEST
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS cli TIMEOUT 900)
endif()

if(OBSCURA_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  file(GLOB OBSCURA_BENCH_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cc")
  if(OBSCURA_BENCH_SOURCES)
    add_executable(obscura_bench ${OBSCURA_BENCH_SOURCES})
    target_link_libraries(obscura_bench PRIVATE obscura benchmark::benchmark benchmark::benchmark_main)
  endif()
endif()

if(OBSCURA_PYTHON)
  add_subdirectory(python)
endif()
