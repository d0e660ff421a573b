#pragma once

#include <filesystem>
#include <functional>
#include <string>

#include <gtest/gtest.h>

namespace obscura::testing {

// ../shared/data (or $OBSCURA_DATA) as seen from the source tree; empty when absent.
std::filesystem::path shared_data_dir();
// ../shared/models (or $OBSCURA_MODELS); empty when absent.
std::filesystem::path shared_models_dir();
// A fresh, empty directory for one test, removed at process exit is not guaranteed.
std::filesystem::path temp_dir(const std::string& name);

// A directory `build` fills once for every process of this test executable: ctest runs
// each test in its own process, and an expensive suite fixture (maps built from the shared
// data) would otherwise be rebuilt for every test. The directory is kept between runs and
// rebuilt when the executable changes (the library is linked in statically) or the paths
// of the shared data and models do (their files are read-only inputs). Concurrent processes wait for the one that builds it; a build
// that throws leaves nothing behind.
std::filesystem::path shared_fixture_dir(const std::string& name,
                                         const std::function<void(const std::filesystem::path&)>& build);

// The message of the obscura::Error that `action` throws, or "no error".
std::string error_of(const std::function<void()>& action);

// An integer test setting from the environment (e.g. OBSCURA_CRASH_TRIALS), or `fallback`.
int env_int(const char* name, int fallback);

}  // namespace obscura::testing

// Skips the current test with a clear message when the shared data / models are absent
// (a user's clone has no ../shared folder).
#define OBSCURA_REQUIRE_DATA()                                                        \
  do {                                                                                \
    if (::obscura::testing::shared_data_dir().empty())                                \
      GTEST_SKIP() << "../shared/data not found (set OBSCURA_DATA to run this test)"; \
  } while (0)

#define OBSCURA_REQUIRE_MODELS()                                                          \
  do {                                                                                    \
    if (::obscura::testing::shared_models_dir().empty())                                  \
      GTEST_SKIP() << "../shared/models not found (set OBSCURA_MODELS to run this test)"; \
  } while (0)
