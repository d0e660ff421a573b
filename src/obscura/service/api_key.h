#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace obscura {

// True when `a` and `b` are equal, in a time that does not depend on where they differ
// or on their lengths: both are hashed (SHA-256) and the digests compared without an
// early exit, so a client timing answers learns nothing about the key.
bool constant_time_equals(std::string_view a, std::string_view b);

// The key in `path`: its first line without surrounding whitespace. Throws naming the
// file when it is missing, empty or holds a key shorter than 16 characters.
std::string read_api_key_file(const std::filesystem::path& path);

// The key a request presents: "Authorization: Bearer KEY" or "X-API-Key: KEY" (header
// values as given; empty when absent).
std::optional<std::string> presented_api_key(std::string_view authorization, std::string_view x_api_key);

}  // namespace obscura
