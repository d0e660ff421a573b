#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "obscura/geometry/camera.h"
#include "obscura/geometry/rigid3d.h"
#include "obscura/io/sqlite_database.h"

namespace obscura {

enum class MapState {
  kBuilding,  // references are being added
  kComplete,  // ready to localize queries
};
std::string map_state_name(MapState state);  // "building" | "complete", as stored

// What a map records about how it was made; a query is checked against it.
struct MapMetadata {
  nlohmann::json obfuscation;  // ObfuscationScheme::to_json()
  nlohmann::json features;     // extractor name + parameters
  nlohmann::json retrieval;    // global descriptor name + parameters
  MapState state = MapState::kBuilding;
  uint64_t seed = 0;
  std::string obscura_version;
  std::string created_at;      // ISO 8601, UTC
};

// One posed reference image as the server stores it: never the original photo, only the
// obfuscated image in its encoding, plus cached features, global descriptor and (for
// segment schemes) the label map.
struct MapReference {
  int64_t id = 0;
  std::string name;
  Camera camera;
  Rigid3d cam_from_world;
  std::string image_format;  // "bilevel-png", "pbm-zst", "png", "jpg"
  std::string image;         // encoded obfuscated image
  std::string features;      // serialized Features blob (versioned, checksummed)
  std::string labels;        // compressed label map, empty when the scheme has none
};

// A map file: one SQLite database. Every write is a transaction, so a process killed at
// any moment leaves the last committed state.
class MapDatabase {
 public:
  static constexpr int kFormatVersion = 1;

  // Creates a new, empty map at `path` (which must not exist).
  static MapDatabase create(const std::filesystem::path& path);
  // Opens an existing map; throws naming the file when it is not an Obscura map, has
  // another format version, or is damaged.
  static MapDatabase open(const std::filesystem::path& path, bool writable = false);

  void write_metadata(const MapMetadata& metadata);
  MapMetadata read_metadata();
  void set_state(MapState state);

  // Inserts or replaces one reference, and its staged build data when given, in one
  // transaction.
  void put_reference(const MapReference& reference, const std::string& staged = "");
  bool has_reference(const std::string& name);
  int64_t count_references();
  std::vector<std::string> reference_names();
  // With `with_images` false the encoded images are left empty (localization needs only
  // features and descriptors; reports and SfM need the images).
  std::vector<MapReference> read_references(bool with_images);
  // The same, one at a time in name order, so a reader can decode each and let its bytes go.
  void for_each_reference(bool with_images, const std::function<void(MapReference&)>& visit);
  std::optional<MapReference> read_reference(const std::string& name, bool with_image);
  // Named binary blobs (the retrieval vocabulary, the global descriptors).
  void put_blob(const std::string& key, const std::string& bytes);
  std::optional<std::string> get_blob(const std::string& key);

  // Per-image data needed only while the map is built (the local features retrieval is
  // trained on, which may come from original images): kept until drop_staged(), which
  // also vacuums them out of the file.
  std::vector<std::pair<std::string, std::string>> read_staged();
  void drop_staged();
  // The end of a build in one transaction: stores `blobs`, drops the staged data and marks
  // the map complete, then vacuums. A build killed in between is either still building
  // with its staged data, or complete.
  void complete_build(const std::vector<std::pair<std::string, std::string>>& blobs);

  // Bytes of the encoded images, features, label maps and blobs, for size reports.
  struct Sizes {
    int64_t images = 0, features = 0, labels = 0, blobs = 0;
  };
  Sizes sizes();

  const std::filesystem::path& path() const { return db_->path(); }

 private:
  explicit MapDatabase(std::unique_ptr<SqliteDatabase> db) : db_(std::move(db)) {}
  std::unique_ptr<SqliteDatabase> db_;
};

}  // namespace obscura
