#include "obscura/testing/testing.h"

#include <cstdlib>
#include <sstream>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include "obscura/util/atomic_file.h"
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

// What the fixture was built from: the executable's identity and the shared folders.
std::string fixture_stamp() {
  const fs::path exe = fs::read_symlink("/proc/self/exe");
  std::ostringstream stamp;
  stamp << exe.string() << '\n'
        << fs::file_size(exe) << '\n'
        << fs::last_write_time(exe).time_since_epoch().count() << '\n'
        << shared_data_dir().string() << '\n'
        << shared_models_dir().string() << '\n';
  return stamp.str();
}

// Holds an exclusive flock on `path` for its lifetime; a thread that holds it already (a
// fixture built from another) does not lock again.
class FileLock {
 public:
  explicit FileLock(const fs::path& path) {
    if (depth_++ > 0) return;
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ >= 0 && ::flock(fd_, LOCK_EX) == 0) return;
    if (fd_ >= 0) ::close(fd_);
    --depth_;
    fail("cannot lock the test fixtures' lock file {}", path.string());
  }
  ~FileLock() {
    if (--depth_ == 0) ::close(fd_);
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  static thread_local int depth_;
  int fd_ = -1;
};
thread_local int FileLock::depth_ = 0;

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

fs::path shared_fixture_dir(const std::string& name, const std::function<void(const fs::path&)>& build) {
  const std::string stamp = fixture_stamp();
  // One fixture per executable path and name, so two build trees do not evict each other.
  const std::string key = std::to_string(std::hash<std::string>{}(stamp.substr(0, stamp.find('\n'))));
  const fs::path root = fs::temp_directory_path() / "obscura_test_fixtures";
  fs::create_directories(root);
  const fs::path dir = root / (name + "-" + key);
  const fs::path stamp_file = dir / "fixture.stamp";
  // One lock for every fixture: builds are rare, and no lock file is left per fixture.
  const FileLock lock(root / ".lock");
  if (fs::exists(stamp_file) && read_file(stamp_file) == stamp) return dir;
  fs::remove_all(dir);
  const fs::path partial = root / (name + "-" + key + ".partial");
  fs::remove_all(partial);
  fs::create_directories(partial);
  try {
    build(partial);
  } catch (...) {
    fs::remove_all(partial);
    throw;
  }
  write_file_atomic(partial / "fixture.stamp", stamp);
  fs::rename(partial, dir);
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
