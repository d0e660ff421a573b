#pragma once

// What the COLMAP text and binary readers share: the checks of names and references.

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>

#include "obscura/io/colmap_model.h"

namespace obscura::colmap_detail {

// Why an image name cannot be used as a path under the image folder, or empty when it can:
// readers join it to --images, so it must stay inside.
std::string unsafe_image_name(const std::string& name);

// Names seen so far, to refuse a second image of the same name (it would shadow the first).
class ImageNames {
 public:
  // The id of the image that already has `name`, if any.
  std::optional<uint32_t> insert(const std::string& name, uint32_t id) {
    const auto [it, inserted] = ids_.emplace(name, id);
    if (inserted) return std::nullopt;
    return it->second;
  }

 private:
  std::map<std::string, uint32_t> ids_;
};

// Tracks must point at existing images and observations; observations at existing points.
// `extension` (".txt", ".bin") names the files in messages.
void check_references(const ColmapModel& model, const std::filesystem::path& dir, std::string_view extension);

}  // namespace obscura::colmap_detail
