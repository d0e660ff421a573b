# libFuzzer targets (configure with -DOBSCURA_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++-14; see
# scripts/fuzz.sh). Each target links a library of just the parsers it exercises, built with
# coverage instrumentation, ASan and UBSan, so a fuzz build does not compile the whole project.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "OBSCURA_FUZZ needs clang for libFuzzer: -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14")
endif()

set(OBSCURA_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
set(OBSCURA_FUZZ_LINK_FLAGS -fsanitize=fuzzer,address,undefined)

include(ParserSources)
obscura_files_named(fuzz_sources ${OBSCURA_PARSER_SOURCE_NAMES})

add_library(obscura_fuzz_parsers STATIC ${fuzz_sources})
target_include_directories(obscura_fuzz_parsers PUBLIC "${PROJECT_SOURCE_DIR}/src")
target_compile_definitions(obscura_fuzz_parsers PUBLIC OBSCURA_VERSION="${PROJECT_VERSION}")
target_compile_options(obscura_fuzz_parsers PUBLIC ${OBSCURA_FUZZ_FLAGS})
target_link_libraries(obscura_fuzz_parsers PUBLIC obscura_deps)

# The request parser needs the localizer's option checks, which need most of the library.
add_library(obscura_fuzz_full STATIC EXCLUDE_FROM_ALL ${OBSCURA_SOURCES})
target_include_directories(obscura_fuzz_full PUBLIC "${PROJECT_SOURCE_DIR}/src")
target_compile_definitions(obscura_fuzz_full PUBLIC OBSCURA_VERSION="${PROJECT_VERSION}")
target_compile_options(obscura_fuzz_full PUBLIC ${OBSCURA_FUZZ_FLAGS})
target_link_libraries(obscura_fuzz_full PUBLIC obscura_deps)

set(OBSCURA_FUZZ_TARGETS image_decode privacy_guard colmap_text colmap_binary map_database hloc_h5 label_map params)
foreach(target ${OBSCURA_FUZZ_TARGETS})
  add_executable(${target}_fuzz ${target}_fuzz.cc)
  target_link_libraries(${target}_fuzz PRIVATE obscura_fuzz_parsers)
  target_link_options(${target}_fuzz PRIVATE ${OBSCURA_FUZZ_LINK_FLAGS})
endforeach()
add_executable(localize_request_fuzz EXCLUDE_FROM_ALL localize_request_fuzz.cc)
target_link_libraries(localize_request_fuzz PRIVATE obscura_fuzz_full)
target_link_options(localize_request_fuzz PRIVATE ${OBSCURA_FUZZ_LINK_FLAGS})

# Seed inputs from the real data (scripts/fuzz.sh runs it; the corpora are not committed).
add_executable(obscura_fuzz_seeds make_seeds.cc)
target_link_libraries(obscura_fuzz_seeds PRIVATE obscura_fuzz_parsers)
target_link_options(obscura_fuzz_seeds PRIVATE -fsanitize=address,undefined)
