#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "obscura/geometry/camera.h"

namespace obscura {

// One line of hloc's query list with intrinsics (`queries_with_intrinsics.txt`):
// `name MODEL WIDTH HEIGHT PARAMS...`, the intrinsics as in COLMAP's cameras.txt.
struct ListedQuery {
  std::string name;
  Camera camera;
  int line = 0;  // 1-based, for messages
};

// Every query of the list in file order; blank lines and lines starting with '#' are
// skipped as hloc does. A line that does not parse, a camera that is not usable or a name
// listed twice is an error naming the file and the line.
std::vector<ListedQuery> read_query_list_with_intrinsics(const std::filesystem::path& file);

}  // namespace obscura
