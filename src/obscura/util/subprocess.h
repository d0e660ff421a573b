#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace obscura {

// The executable `name` would run as: `name` itself when it contains a '/', else the
// first executable file of that name in the ':'-separated `search_path` (as $PATH).
// Empty when there is none.
std::filesystem::path find_executable(std::string_view name, std::string_view search_path);
// find_executable with the process's $PATH.
std::filesystem::path find_executable(std::string_view name);

// Runs `argv[0]` (resolved with find_executable) with the arguments `argv` directly,
// without a shell, so no argument is ever interpreted. Its stdout and stderr are
// appended to `log_file`. Returns the exit status (128 + N when killed by signal N).
// Throws naming the program when it is not found or cannot be started.
int run_subprocess(const std::vector<std::string>& argv, const std::filesystem::path& log_file);

// The last `max_bytes` of a file, cut at a line start (for error messages).
std::string file_tail(const std::filesystem::path& path, size_t max_bytes);

}  // namespace obscura
