#pragma once

#include <filesystem>
#include <string_view>

namespace obscura {

// Fails, naming `what` (e.g. "map") and the path, when a file could not be written at
// `path` later: it is a directory, or its folder is missing or not writable. Long jobs call
// it first so that a bad output path costs nothing.
void check_output_file(const std::filesystem::path& path, std::string_view what);

}  // namespace obscura
