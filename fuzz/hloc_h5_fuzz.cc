// hloc HDF5 files: features, matches and global descriptors read from one mutated file.

#include <cstddef>
#include <cstdint>

#include "fuzz_input.h"
#include "obscura/features/hloc_h5.h"
#include "obscura/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = obscura::fuzz::scratch_dir() / "file.h5";
  obscura::fuzz::write_scratch(path, std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    const std::vector<std::string> names = obscura::list_hloc_features(path);
    for (size_t i = 0; i < names.size() && i < 8; ++i) obscura::read_hloc_features(path, names[i]);
  } catch (const obscura::Error&) {
  }
  try {
    obscura::read_hloc_global_descriptors(path);
  } catch (const obscura::Error&) {
  }
  try {
    obscura::read_hloc_matches(path, "a.jpg", "b.jpg", 16, 16);
  } catch (const obscura::Error&) {
  }
  return 0;
}
