#include "obscura/util/output_path.h"

#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "obscura/util/error.h"

namespace obscura {
namespace fs = std::filesystem;

void check_output_file(const fs::path& path, std::string_view what) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) fail("{} {} is a directory; expected a file path", what, path.string());
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec)) fail("{} {}: folder {} does not exist", what, path.string(), dir.string());
  if (::access(dir.c_str(), W_OK) != 0) {
    fail("{} {}: cannot write in {}: {}", what, path.string(), dir.string(), std::strerror(errno));
  }
}

}  // namespace obscura
