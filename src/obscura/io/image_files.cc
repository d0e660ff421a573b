#include "obscura/io/image_files.h"

#include <algorithm>
#include <array>
#include <cctype>

namespace obscura {

namespace fs = std::filesystem;

bool has_image_extension(const fs::path& path, ImageFileKind kind) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  static constexpr std::array<const char*, 7> kPhotos = {".jpg", ".jpeg", ".png", ".tif", ".tiff", ".bmp", ".webp"};
  static constexpr std::array<const char*, 4> kEncodings = {".pbm", ".pgm", ".ppm", ".zst"};
  auto in = [&](const auto& list) { return std::find(list.begin(), list.end(), extension) != list.end(); };
  return in(kPhotos) || (kind == ImageFileKind::kAny && in(kEncodings));
}

std::vector<ImageFile> list_image_files(const fs::path& dir, ImageFileKind kind) {
  std::vector<ImageFile> files;
  for (const fs::directory_entry& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.is_regular_file() && has_image_extension(entry.path(), kind)) {
      files.push_back({entry.path(), entry.path().lexically_relative(dir).generic_string()});
    }
  }
  std::sort(files.begin(), files.end(), [](const ImageFile& a, const ImageFile& b) { return a.name < b.name; });
  return files;
}

std::vector<ImageFile> collect_image_files(const std::vector<fs::path>& inputs, ImageFileKind kind) {
  std::vector<ImageFile> files;
  for (const fs::path& input : inputs) {
    if (fs::is_directory(input)) {
      for (ImageFile& file : list_image_files(input, kind)) files.push_back(std::move(file));
    } else {
      files.push_back({input, input.filename().string()});
    }
  }
  return files;
}

}  // namespace obscura
