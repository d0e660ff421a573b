#include "obscura/map/map_database.h"

#include "obscura/util/error.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

constexpr const char* kSchema = R"sql(
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE reference_images (
  reference_id INTEGER PRIMARY KEY,
  name TEXT UNIQUE NOT NULL,
  camera TEXT NOT NULL,
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  tx REAL NOT NULL, ty REAL NOT NULL, tz REAL NOT NULL,
  image_format TEXT NOT NULL,
  image BLOB NOT NULL,
  features BLOB NOT NULL,
  labels BLOB);
CREATE TABLE blobs (key TEXT PRIMARY KEY, value BLOB NOT NULL);
CREATE TABLE staged (name TEXT PRIMARY KEY, value BLOB NOT NULL);
)sql";

std::string meta_value(SqliteDatabase& db, const std::string& key) {
  SqliteStatement statement = db.prepare("SELECT value FROM meta WHERE key = ?");
  statement.bind(1, key);
  if (!statement.step()) fail("{}: map metadata has no '{}'", db.path().string(), key);
  return statement.column_text(0);
}

void put_meta(SqliteDatabase& db, const std::string& key, const std::string& value) {
  db.prepare("INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)").bind(1, key).bind(2, value).run();
}

nlohmann::json parse_meta_json(SqliteDatabase& db, const std::string& key) {
  try {
    return nlohmann::json::parse(meta_value(db, key));
  } catch (const nlohmann::json::exception& e) {
    fail("{}: map metadata '{}' is not valid JSON: {}", db.path().string(), key, e.what());
  }
}

MapReference reference_from_row(SqliteDatabase& db, SqliteStatement& row, bool with_image) {
  MapReference reference;
  reference.id = row.column_int(0);
  reference.name = row.column_text(1);
  try {
    reference.camera = Camera::parse(row.column_text(2));
  } catch (const Error& e) {
    fail("{}: reference '{}': {}", db.path().string(), reference.name, e.what());
  }
  const Eigen::Quaterniond q(row.column_double(3), row.column_double(4), row.column_double(5), row.column_double(6));
  reference.cam_from_world = Rigid3d(q, Eigen::Vector3d(row.column_double(7), row.column_double(8), row.column_double(9)));
  reference.image_format = row.column_text(10);
  if (with_image) reference.image = row.column_blob(11);
  reference.features = row.column_blob(12);
  reference.labels = row.column_blob(13);
  return reference;
}

std::string reference_columns(bool with_image) {
  return std::string("reference_id, name, camera, qw, qx, qy, qz, tx, ty, tz, image_format, ") +
         (with_image ? "image" : "NULL") + ", features, labels";
}

}  // namespace

MapDatabase MapDatabase::create(const fs::path& path) {
  if (fs::exists(path)) fail("{} already exists", path.string());
  auto db = std::make_unique<SqliteDatabase>(path, SqliteDatabase::Mode::kCreate);
  // WAL would leave -wal / -shm files beside the map; a single file is easier to ship.
  db->execute("PRAGMA journal_mode=DELETE");
  SqliteTransaction transaction(*db);
  db->execute(kSchema);
  put_meta(*db, "format", "obscura-map");
  put_meta(*db, "format_version", std::to_string(kFormatVersion));
  transaction.commit();
  return MapDatabase(std::move(db));
}

MapDatabase MapDatabase::open(const fs::path& path, bool writable) {
  auto db = std::make_unique<SqliteDatabase>(
      path, writable ? SqliteDatabase::Mode::kReadWrite : SqliteDatabase::Mode::kReadOnly);
  // Reading the schema is the first access, so a non-database file fails here.
  if (!db->has_table("meta") || !db->has_table("reference_images")) {
    fail("{} is not an Obscura map (no meta / reference_images tables)", path.string());
  }
  if (meta_value(*db, "format") != "obscura-map") fail("{} is not an Obscura map", path.string());
  const std::string version = meta_value(*db, "format_version");
  if (version != std::to_string(kFormatVersion)) {
    fail("{} has map format version {}, this obscura reads version {}", path.string(), version, kFormatVersion);
  }
  return MapDatabase(std::move(db));
}

std::string map_state_name(MapState state) { return state == MapState::kComplete ? "complete" : "building"; }

void MapDatabase::write_metadata(const MapMetadata& metadata) {
  SqliteTransaction transaction(*db_);
  put_meta(*db_, "obfuscation", metadata.obfuscation.dump());
  put_meta(*db_, "features", metadata.features.dump());
  put_meta(*db_, "retrieval", metadata.retrieval.dump());
  put_meta(*db_, "state", map_state_name(metadata.state));
  put_meta(*db_, "seed", std::to_string(metadata.seed));
  put_meta(*db_, "obscura_version", metadata.obscura_version);
  put_meta(*db_, "created_at", metadata.created_at);
  transaction.commit();
}

MapMetadata MapDatabase::read_metadata() {
  MapMetadata metadata;
  metadata.obfuscation = parse_meta_json(*db_, "obfuscation");
  metadata.features = parse_meta_json(*db_, "features");
  metadata.retrieval = parse_meta_json(*db_, "retrieval");
  const std::string state = meta_value(*db_, "state");
  if (state == "complete") {
    metadata.state = MapState::kComplete;
  } else if (state != "building") {
    fail("{}: map metadata 'state': expected building or complete, got '{}'", path().string(), state);
  }
  try {
    metadata.seed = std::stoull(meta_value(*db_, "seed"));
  } catch (const std::exception&) {
    fail("{}: map metadata 'seed' is not an integer", path().string());
  }
  metadata.obscura_version = meta_value(*db_, "obscura_version");
  metadata.created_at = meta_value(*db_, "created_at");
  return metadata;
}

void MapDatabase::set_state(MapState state) {
  SqliteTransaction transaction(*db_);
  put_meta(*db_, "state", map_state_name(state));
  transaction.commit();
}

void MapDatabase::put_reference(const MapReference& reference, const std::string& staged) {
  SqliteTransaction transaction(*db_);
  SqliteStatement insert = db_->prepare(
      "INSERT OR REPLACE INTO reference_images (name, camera, qw, qx, qy, qz, tx, ty, tz, image_format, image, "
      "features, labels) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
  const Eigen::Quaterniond& q = reference.cam_from_world.rotation;
  const Eigen::Vector3d& t = reference.cam_from_world.translation;
  insert.bind(1, reference.name).bind(2, reference.camera.to_string());
  insert.bind(3, q.w()).bind(4, q.x()).bind(5, q.y()).bind(6, q.z());
  insert.bind(7, t.x()).bind(8, t.y()).bind(9, t.z());
  insert.bind(10, reference.image_format).bind_blob(11, reference.image).bind_blob(12, reference.features);
  if (reference.labels.empty()) {
    insert.bind_null(13);
  } else {
    insert.bind_blob(13, reference.labels);
  }
  insert.run();
  if (!staged.empty()) {
    db_->prepare("INSERT OR REPLACE INTO staged (name, value) VALUES (?, ?)").bind(1, reference.name).bind_blob(2, staged).run();
  }
  transaction.commit();
}

bool MapDatabase::has_reference(const std::string& name) {
  SqliteStatement statement = db_->prepare("SELECT 1 FROM reference_images WHERE name = ?");
  statement.bind(1, name);
  return statement.step();
}

int64_t MapDatabase::count_references() {
  SqliteStatement statement = db_->prepare("SELECT COUNT(*) FROM reference_images");
  statement.step();
  return statement.column_int(0);
}

std::vector<std::string> MapDatabase::reference_names() {
  SqliteStatement statement = db_->prepare("SELECT name FROM reference_images ORDER BY name");
  std::vector<std::string> names;
  while (statement.step()) names.push_back(statement.column_text(0));
  return names;
}

std::vector<MapReference> MapDatabase::read_references(bool with_images) {
  std::vector<MapReference> references;
  for_each_reference(with_images, [&](MapReference& reference) { references.push_back(std::move(reference)); });
  return references;
}

void MapDatabase::for_each_reference(bool with_images, const std::function<void(MapReference&)>& visit) {
  SqliteStatement statement =
      db_->prepare("SELECT " + reference_columns(with_images) + " FROM reference_images ORDER BY name");
  while (statement.step()) {
    MapReference reference = reference_from_row(*db_, statement, with_images);
    visit(reference);
  }
}

std::optional<MapReference> MapDatabase::read_reference(const std::string& name, bool with_image) {
  SqliteStatement statement =
      db_->prepare("SELECT " + reference_columns(with_image) + " FROM reference_images WHERE name = ?");
  statement.bind(1, name);
  if (!statement.step()) return std::nullopt;
  return reference_from_row(*db_, statement, with_image);
}

void MapDatabase::put_blob(const std::string& key, const std::string& bytes) {
  SqliteTransaction transaction(*db_);
  db_->prepare("INSERT OR REPLACE INTO blobs (key, value) VALUES (?, ?)").bind(1, key).bind_blob(2, bytes).run();
  transaction.commit();
}

std::optional<std::string> MapDatabase::get_blob(const std::string& key) {
  SqliteStatement statement = db_->prepare("SELECT value FROM blobs WHERE key = ?");
  statement.bind(1, key);
  if (!statement.step()) return std::nullopt;
  return statement.column_blob(0);
}

std::vector<std::pair<std::string, std::string>> MapDatabase::read_staged() {
  SqliteStatement statement = db_->prepare("SELECT name, value FROM staged ORDER BY name");
  std::vector<std::pair<std::string, std::string>> staged;
  while (statement.step()) staged.emplace_back(statement.column_text(0), statement.column_blob(1));
  return staged;
}

void MapDatabase::drop_staged() {
  {
    SqliteTransaction transaction(*db_);
    db_->execute("DELETE FROM staged");
    transaction.commit();
  }
  db_->execute("VACUUM");
}

void MapDatabase::complete_build(const std::vector<std::pair<std::string, std::string>>& blobs) {
  {
    SqliteTransaction transaction(*db_);
    for (const auto& [key, bytes] : blobs) {
      db_->prepare("INSERT OR REPLACE INTO blobs (key, value) VALUES (?, ?)").bind(1, key).bind_blob(2, bytes).run();
    }
    db_->execute("DELETE FROM staged");
    put_meta(*db_, "state", map_state_name(MapState::kComplete));
    transaction.commit();
  }
  db_->execute("VACUUM");
}

MapDatabase::Sizes MapDatabase::sizes() {
  SqliteStatement statement = db_->prepare(
      "SELECT COALESCE(SUM(LENGTH(image)),0), COALESCE(SUM(LENGTH(features)),0), "
      "COALESCE(SUM(LENGTH(labels)),0), (SELECT COALESCE(SUM(LENGTH(value)),0) FROM blobs) FROM reference_images");
  statement.step();
  return {statement.column_int(0), statement.column_int(1), statement.column_int(2), statement.column_int(3)};
}

}  // namespace obscura
