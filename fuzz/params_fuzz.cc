// --set / --feature-set items: parsing and every typed getter on every key.

#include <cstddef>
#include <cstdint>
#include <sstream>

#include "obscura/util/error.h"
#include "obscura/util/params.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::vector<std::string> items;
  std::istringstream lines(std::string(reinterpret_cast<const char*>(data), size));
  for (std::string line; std::getline(lines, line);) items.push_back(line);
  try {
    const obscura::Params params = obscura::Params::parse(items, "--set");
    for (const auto& [key, value] : params.values()) {
      try {
        params.get_int(key, 0);
      } catch (const obscura::Error&) {
      }
      try {
        params.get_double(key, 0);
      } catch (const obscura::Error&) {
      }
      try {
        params.get_bool(key, false);
      } catch (const obscura::Error&) {
      }
      try {
        params.get_choice(key, "a", {"a", "b"});
      } catch (const obscura::Error&) {
      }
    }
    const obscura::Params round_trip = obscura::Params::parse(
        [&] {
          std::vector<std::string> again;
          for (const auto& [key, value] : params.values()) again.push_back(key + "=" + value);
          return again;
        }(),
        "--set");
    if (!(round_trip == params)) __builtin_trap();
    params.check_all_used("fuzz");
  } catch (const obscura::Error&) {
  }
  return 0;
}
