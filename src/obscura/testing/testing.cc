#include "obscura/testing/testing.h"

#include <cstdlib>

#include <unistd.h>

#include "obscura/util/error.h"

namespace obscura::testing {
namespace fs = std::filesystem;
namespace {

fs::path from_env_or_source(const char* variable, const char* relative) {
  if (const char* value = std::getenv(variable); value && *value) {
    return fs::is_directory(value) ? fs::path(value) : fs::path();
  }
  const fs::path candidate = fs::path(OBSCURA_SOURCE_DIR) / relative;
  return fs::is_directory(candidate) ? fs::weakly_canonical(candidate) : fs::path();
}

}  // namespace

fs::path shared_data_dir() { return from_env_or_source("OBSCURA_DATA", "../shared/data"); }

fs::path shared_models_dir() {
  return from_env_or_source("OBSCURA_MODELS", "../shared/models");
}

fs::path temp_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("obscura_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string error_of(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& e) {
    return e.what();
  }
  return "no error";
}

int env_int(const char* name, int fallback) {
  const char* value = std::getenv(name);
  return value ? std::atoi(value) : fallback;
}

}  // namespace obscura::testing
