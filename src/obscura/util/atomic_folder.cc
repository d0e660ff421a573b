#include "obscura/util/atomic_folder.h"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <string>

#include "obscura/util/error.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

constexpr std::string_view kStagingInfix = ".staging-";

// ".NAME.staging-PID": hidden, beside `dir` (so on its file system), owned by one process.
std::string staging_prefix(const fs::path& dir) {
  std::string prefix = ".";  // appended step by step: GCC 12 warns (-Wrestrict) on "." + string
  prefix += dir.filename().string();
  prefix += kStagingInfix;
  return prefix;
}

bool process_alive(long pid) { return pid > 0 && (::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM); }

void remove_stale_staging(const fs::path& dir) {
  const std::string prefix = staging_prefix(dir);
  std::error_code ec;
  if (!fs::exists(dir)) {
    // A run killed between the two renames of the fallback swap: its `.old` folder is the
    // previous complete output; put it back.
    for (const fs::directory_entry& entry : fs::directory_iterator(dir.parent_path(), ec)) {
      const std::string name = entry.path().filename().string();
      if (name.rfind(prefix, 0) == 0 && name.size() > 4 && name.compare(name.size() - 4, 4, ".old") == 0) {
        fs::rename(entry.path(), dir, ec);
        break;
      }
    }
  }
  for (const fs::directory_entry& entry : fs::directory_iterator(dir.parent_path(), ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    long pid = 0;
    try {
      pid = std::stol(name.substr(prefix.size()));
    } catch (const std::exception&) {
      continue;
    }
    if (pid != ::getpid() && process_alive(pid)) continue;  // another run's, still working
    fs::remove_all(entry.path(), ec);
  }
}

void carry_over(const fs::path& from, const fs::path& to, const std::vector<std::string>& owned) {
  for (const fs::directory_entry& entry : fs::directory_iterator(from)) {
    const std::string name = entry.path().filename().string();
    // A writer's own file left out this time (say a table with nothing to show) would
    // otherwise survive from the previous run and mix two runs.
    if (std::find(owned.begin(), owned.end(), name) != owned.end()) continue;
    const fs::path target = to / entry.path().filename();
    if (fs::exists(fs::symlink_status(target))) continue;  // the new run wrote its own
    if (entry.is_symlink()) {
      fs::copy_symlink(entry.path(), target);
    } else if (entry.is_directory()) {
      fs::copy(entry.path(), target, fs::copy_options::recursive | fs::copy_options::create_hard_links);
    } else {
      fs::create_hard_link(entry.path(), target);
    }
  }
}

}  // namespace

void replace_folder_atomic(const fs::path& dir_in, const std::vector<std::string>& owned,
                           const std::function<void(const fs::path& staging)>& write) {
  fs::path dir = fs::absolute(dir_in).lexically_normal();
  if (!dir.has_filename()) dir = dir.parent_path();  // "out/" names the folder "out"
  if (dir == dir.root_path()) fail("output folder {}: cannot replace the root folder", dir_in.string());
  if (fs::exists(dir) && !fs::is_directory(dir)) fail("output folder {} exists and is not a folder", dir_in.string());
  if (!fs::is_directory(dir.parent_path())) fail("output folder {}: {} does not exist", dir_in.string(), dir.parent_path().string());
  remove_stale_staging(dir);

  const fs::path staging = dir.parent_path() / (staging_prefix(dir) + std::to_string(::getpid()));
  fs::create_directory(staging);
  try {
    write(staging);
    if (fs::exists(dir)) carry_over(dir, staging, owned);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(staging, ec);
    throw;
  }

  if (!fs::exists(dir)) {
    fs::rename(staging, dir);
    return;
  }
  if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, dir.c_str(), RENAME_EXCHANGE) != 0) {
    const int error = errno;
    if (error != EINVAL && error != ENOSYS) {
      fail("cannot swap the new output into {}: {}", dir.string(), std::strerror(error));
    }
    // A file system without RENAME_EXCHANGE: two renames; a kill between them leaves the
    // previous run complete in a `.old` folder beside `dir`.
    const fs::path old = dir.parent_path() / (staging_prefix(dir) + std::to_string(::getpid()) + ".old");
    fs::rename(dir, old);
    fs::rename(staging, dir);
    fs::remove_all(old);
    return;
  }
  fs::remove_all(staging);  // now the previous contents
}

}  // namespace obscura
