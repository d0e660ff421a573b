#include "obscura/service/api_key.h"

#include <array>
#include <cstdint>

#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"
#include "obscura/util/sha256.h"

namespace obscura {
namespace {

std::string_view trim(std::string_view text) {
  const size_t begin = text.find_first_not_of(" \t\r\n");
  if (begin == std::string_view::npos) return {};
  const size_t end = text.find_last_not_of(" \t\r\n");
  return text.substr(begin, end - begin + 1);
}

std::array<uint8_t, 32> digest(std::string_view text) {
  Sha256 hash;
  hash.update(text);
  return hash.finish();
}

}  // namespace

bool constant_time_equals(std::string_view a, std::string_view b) {
  const std::array<uint8_t, 32> da = digest(a);
  const std::array<uint8_t, 32> db = digest(b);
  // volatile keeps the compiler from turning the loop into an early-exit comparison.
  volatile uint8_t difference = 0;
  for (size_t i = 0; i < da.size(); ++i) difference = difference | (da[i] ^ db[i]);
  return difference == 0;
}

std::string read_api_key_file(const std::filesystem::path& path) {
  if (!std::filesystem::is_regular_file(path)) fail("--api-key-file {}: no such file", path.string());
  const std::string contents = read_file(path);
  const std::string_view first_line = std::string_view(contents).substr(0, contents.find('\n'));
  const std::string key(trim(first_line));
  if (key.empty()) fail("--api-key-file {}: the first line is empty (expected the API key)", path.string());
  if (key.size() < 16) {
    fail("--api-key-file {}: the key has {} characters, expected at least 16", path.string(), key.size());
  }
  return key;
}

std::optional<std::string> presented_api_key(std::string_view authorization, std::string_view x_api_key) {
  constexpr std::string_view kBearer = "Bearer ";
  if (authorization.substr(0, kBearer.size()) == kBearer) {
    return std::string(trim(authorization.substr(kBearer.size())));
  }
  if (!x_api_key.empty()) return std::string(trim(x_api_key));
  return std::nullopt;
}

}  // namespace obscura
