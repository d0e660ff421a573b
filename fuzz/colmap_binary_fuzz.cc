// COLMAP binary models: cameras.bin, images.bin and points3D.bin from one input.

#include <cstddef>
#include <cstdint>

#include "fuzz_input.h"
#include "obscura/io/colmap_model.h"
#include "obscura/util/error.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<std::string> files = obscura::fuzz::split_fields(data, size, 3);
  const std::filesystem::path dir = obscura::fuzz::scratch_dir() / "binary";
  std::filesystem::create_directories(dir);
  obscura::fuzz::write_scratch(dir / "cameras.bin", files[0]);
  obscura::fuzz::write_scratch(dir / "images.bin", files[1]);
  obscura::fuzz::write_scratch(dir / "points3D.bin", files[2]);
  try {
    const obscura::ColmapModel model = obscura::read_colmap_binary(dir);
    for (const auto& [id, image] : model.images) model.camera_of(image);
  } catch (const obscura::Error&) {
  }
  return 0;
}
