#pragma once

// Helpers shared by the fuzz targets: splitting one input into several files or fields,
// and a per-process scratch folder for readers that take paths.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>
#include <vector>

namespace obscura::fuzz {

// Fields of the input separated by kSeparator, at most `count` (the last takes the rest),
// so one mutated input describes several files; missing fields are empty.
inline constexpr std::string_view kSeparator = "\n#####\n";

inline std::vector<std::string> split_fields(const uint8_t* data, size_t size, size_t count) {
  std::string_view rest(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> fields;
  while (fields.size() + 1 < count) {
    const size_t at = rest.find(kSeparator);
    if (at == std::string_view::npos) break;
    fields.emplace_back(rest.substr(0, at));
    rest.remove_prefix(at + kSeparator.size());
  }
  fields.emplace_back(rest);
  fields.resize(count);
  return fields;
}

inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    const char* tmp = std::getenv("TMPDIR");
    std::filesystem::path path = std::filesystem::path(tmp ? tmp : "/tmp") /
                                 ("obscura-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(path);
    return path;
  }();
  return dir;
}

// Writes a scratch file without write_file_atomic's fsync, which would cap a target at a
// few dozen executions per second.
inline void write_scratch(const std::filesystem::path& path, std::string_view bytes) {
  std::ofstream(path, std::ios::binary | std::ios::trunc).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace obscura::fuzz
