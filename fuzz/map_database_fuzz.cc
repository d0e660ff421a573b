// Opening a map file and reading everything a server or `map info` reads from it.

#include <cstddef>
#include <cstdint>

#include "fuzz_input.h"
#include "obscura/map/map_database.h"
#include "obscura/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path path = obscura::fuzz::scratch_dir() / "map.obscura";
  obscura::fuzz::write_scratch(path, std::string_view(reinterpret_cast<const char*>(data), size));
  try {
    obscura::MapDatabase map = obscura::MapDatabase::open(path);
    map.read_metadata();
    map.count_references();
    for (const std::string& name : map.reference_names()) map.read_reference(name, /*with_image=*/true);
    map.read_references(/*with_images=*/false);
    map.get_blob("global_descriptors");
    map.get_blob("vlad_vocabulary");
    map.sizes();
  } catch (const obscura::Error&) {
  }
  return 0;
}
