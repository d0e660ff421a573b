#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace obscura {

// An image file found in a folder and its name relative to that folder ('/'-separated),
// by which outputs, label maps and model images are matched.
struct ImageFile {
  std::filesystem::path path;
  std::string name;
};

enum class ImageFileKind {
  kPhoto,  // .jpg .jpeg .png .tif .tiff .bmp .webp (any case)
  kAny,    // photos plus the two-valued encodings: .pbm .pgm .ppm and .zst (PBM+zstd)
};

bool has_image_extension(const std::filesystem::path& path, ImageFileKind kind);

// The folder's image files, recursively, sorted by name. Names are lexical: a symbolic
// link is named by where it lies, never by its target (which could lie outside the folder).
std::vector<ImageFile> list_image_files(const std::filesystem::path& dir, ImageFileKind kind);

// What a command is given: files are taken as given (any extension; a non-image fails
// later with a clear reason) and named by their file name; folders contribute
// list_image_files(folder, kind).
std::vector<ImageFile> collect_image_files(const std::vector<std::filesystem::path>& inputs, ImageFileKind kind);

}  // namespace obscura
