#include "obscura/sfm/colmap_database.h"

#include <cstring>
#include <set>

#include "obscura/io/sqlite_database.h"
#include "obscura/util/error.h"

namespace obscura {
namespace fs = std::filesystem;
namespace {

template <typename T>
std::string_view as_bytes(const std::vector<T>& values) {
  return {reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T)};
}

void require_tables(SqliteDatabase& db) {
  for (const char* table : {"images", "keypoints", "matches", "two_view_geometries"}) {
    if (!db.has_table(table)) {
      fail("{}: not a COLMAP database (no table '{}'); COLMAP's feature_importer creates one", db.path().string(),
           table);
    }
  }
}

std::map<std::string, int64_t> image_ids(SqliteDatabase& db) {
  std::map<std::string, int64_t> ids;
  SqliteStatement select = db.prepare("SELECT image_id, name FROM images");
  while (select.step()) ids[select.column_text(1)] = select.column_int(0);
  return ids;
}

}  // namespace

int64_t colmap_pair_id(int64_t image_id1, int64_t image_id2) {
  if (image_id1 > image_id2) std::swap(image_id1, image_id2);
  return image_id1 * kColmapMaxImageId + image_id2;
}

std::pair<int64_t, int64_t> colmap_image_pair(int64_t pair_id) {
  return {pair_id / kColmapMaxImageId, pair_id % kColmapMaxImageId};
}

std::map<std::string, int64_t> read_colmap_image_ids(const fs::path& database) {
  SqliteDatabase db(database, SqliteDatabase::Mode::kReadOnly);
  require_tables(db);
  return image_ids(db);
}

void write_colmap_keypoints_and_matches(const fs::path& database,
                                        const std::map<std::string, std::vector<Keypoint>>& keypoints,
                                        const std::vector<ColmapPairMatches>& pairs) {
  SqliteDatabase db(database, SqliteDatabase::Mode::kReadWrite);
  require_tables(db);
  const std::map<std::string, int64_t> ids = image_ids(db);
  auto id_of = [&](const std::string& name) {
    const auto it = ids.find(name);
    if (it == ids.end()) fail("{}: no image named '{}' in the COLMAP database", database.string(), name);
    return it->second;
  };
  auto keypoint_count = [&](const std::string& name) -> size_t {
    const auto it = keypoints.find(name);
    if (it == keypoints.end()) fail("{}: matches for '{}', which has no keypoints given", database.string(), name);
    return it->second.size();
  };

  SqliteTransaction transaction(db);
  SqliteStatement put_keypoints =
      db.prepare("INSERT OR REPLACE INTO keypoints (image_id, rows, cols, data) VALUES (?, ?, 2, ?)");
  for (const auto& [name, points] : keypoints) {
    std::vector<float> rows;
    rows.reserve(points.size() * 2);
    for (const Keypoint& point : points) rows.insert(rows.end(), {point.x, point.y});
    put_keypoints.bind(1, id_of(name)).bind(2, static_cast<int64_t>(points.size())).bind_blob(3, as_bytes(rows));
    put_keypoints.run();
    put_keypoints.reset();
  }

  db.execute("DELETE FROM matches");
  db.execute("DELETE FROM two_view_geometries");
  SqliteStatement put_matches = db.prepare("INSERT INTO matches (pair_id, rows, cols, data) VALUES (?, ?, 2, ?)");
  std::set<int64_t> written;
  for (const ColmapPairMatches& pair : pairs) {
    const std::string context = fmt::format("{}: pair {} {}", database.string(), pair.image1, pair.image2);
    const int64_t id1 = id_of(pair.image1), id2 = id_of(pair.image2);
    if (id1 == id2) fail("{}: an image paired with itself", context);
    if (!written.insert(colmap_pair_id(id1, id2)).second) fail("{}: the pair is given twice", context);
    check_matches(pair.matches, keypoint_count(pair.image1), keypoint_count(pair.image2), context);
    if (pair.matches.empty()) continue;
    std::vector<uint32_t> rows;
    rows.reserve(pair.matches.size() * 2);
    for (const Match& match : pair.matches) {
      const auto first = static_cast<uint32_t>(match.query), second = static_cast<uint32_t>(match.reference);
      if (id1 < id2) {
        rows.insert(rows.end(), {first, second});
      } else {
        rows.insert(rows.end(), {second, first});
      }
    }
    put_matches.bind(1, colmap_pair_id(id1, id2))
        .bind(2, static_cast<int64_t>(pair.matches.size()))
        .bind_blob(3, as_bytes(rows));
    put_matches.run();
    put_matches.reset();
  }
  transaction.commit();
}

ColmapDatabaseSummary read_colmap_database_summary(const fs::path& database) {
  SqliteDatabase db(database, SqliteDatabase::Mode::kReadOnly);
  require_tables(db);
  ColmapDatabaseSummary summary;
  auto scalar = [&](const char* sql) {
    SqliteStatement statement = db.prepare(sql);
    return statement.step() && !statement.column_is_null(0) ? statement.column_int(0) : int64_t{0};
  };
  summary.images = static_cast<int>(scalar("SELECT COUNT(*) FROM images"));
  summary.cameras = static_cast<int>(scalar("SELECT COUNT(*) FROM cameras"));
  summary.keypoints = scalar("SELECT SUM(rows) FROM keypoints");
  summary.matched_pairs = static_cast<int>(scalar("SELECT COUNT(*) FROM matches WHERE rows > 0"));
  summary.matches = scalar("SELECT SUM(rows) FROM matches");
  summary.verified_pairs = static_cast<int>(scalar("SELECT COUNT(*) FROM two_view_geometries WHERE rows > 0"));
  summary.inlier_matches = scalar("SELECT SUM(rows) FROM two_view_geometries");
  return summary;
}

std::vector<std::pair<uint32_t, uint32_t>> read_colmap_matches(const fs::path& database, int64_t image_id1,
                                                               int64_t image_id2) {
  SqliteDatabase db(database, SqliteDatabase::Mode::kReadOnly);
  require_tables(db);
  SqliteStatement select = db.prepare("SELECT rows, cols, data FROM matches WHERE pair_id = ?");
  select.bind(1, colmap_pair_id(image_id1, image_id2));
  std::vector<std::pair<uint32_t, uint32_t>> matches;
  if (!select.step()) return matches;
  const int64_t rows = select.column_int(0);
  const std::string data = select.column_blob(2);
  if (select.column_int(1) != 2 || rows < 0 || data.size() != static_cast<size_t>(rows) * 2 * sizeof(uint32_t)) {
    fail("{}: matches of pair {}: expected {} rows of 2 uint32, got {} columns and {} bytes", database.string(),
         colmap_pair_id(image_id1, image_id2), rows, select.column_int(1), data.size());
  }
  matches.resize(static_cast<size_t>(rows));
  for (size_t i = 0; i < matches.size(); ++i) {
    std::memcpy(&matches[i].first, data.data() + i * 8, 4);
    std::memcpy(&matches[i].second, data.data() + i * 8 + 4, 4);
  }
  return matches;
}

}  // namespace obscura
