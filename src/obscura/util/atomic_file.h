#pragma once

#include <filesystem>
#include <string_view>

namespace obscura {

// Writes `bytes` to `path` so that readers see either the old file or the complete new
// one, never a half-written file: the data go to a temporary file in the same directory,
// are flushed to disk, and the temporary is renamed over `path`.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes);

// Reads a whole file; throws obscura::Error naming the path when it cannot.
std::string read_file(const std::filesystem::path& path);

// A temporary path beside `path` for writers that produce the file themselves (SQLite,
// OpenCV encoders); commit_atomic() renames it into place.
std::filesystem::path temporary_sibling(const std::filesystem::path& path);
void commit_atomic(const std::filesystem::path& temporary, const std::filesystem::path& path);

// Fails, naming `what` (e.g. "--out") and the path, when a file could not be written at
// `path` later: it is a directory, or its folder is missing or not writable. Long jobs call
// it first so that a bad output path costs nothing.
void check_output_file(const std::filesystem::path& path, std::string_view what);

}  // namespace obscura
