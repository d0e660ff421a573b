// Keypoints and matches written into a database that COLMAP itself created (`colmap
// database_creator`, so the schema is the installed COLMAP's), read back row by row.

#include "obscura/sfm/colmap_database.h"

#include <cstring>

#include <gtest/gtest.h>

#include "obscura/io/sqlite_database.h"
#include "obscura/testing/testing.h"
#include "obscura/util/error.h"
#include "obscura/util/subprocess.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;
using testing::error_of;

TEST(ColmapDatabase, PairIdsFollowColmap) {
  // COLMAP 3.8: pair_id = smaller · 2147483647 + larger, whichever order is given.
  EXPECT_EQ(colmap_pair_id(1, 2), int64_t{2147483647} + 2);
  EXPECT_EQ(colmap_pair_id(2, 1), int64_t{2147483647} + 2);
  EXPECT_EQ(colmap_pair_id(7, 3), int64_t{3} * 2147483647 + 7);
  EXPECT_EQ(colmap_image_pair(colmap_pair_id(12, 5)), std::make_pair(int64_t{5}, int64_t{12}));
  EXPECT_EQ(colmap_image_pair(colmap_pair_id(100000, 99999)), std::make_pair(int64_t{99999}, int64_t{100000}));
}

class ColmapDatabaseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (find_executable("colmap").empty()) GTEST_SKIP() << "colmap is not installed (Debian package colmap)";
    dir_ = testing::temp_dir("colmap_database");
    database_ = dir_ / "database.db";
    ASSERT_EQ(run_subprocess({"colmap", "database_creator", "--database_path", database_.string()}, dir_ / "log"), 0);
    SqliteDatabase db(database_, SqliteDatabase::Mode::kReadWrite);
    db.execute("INSERT INTO cameras (camera_id, model, width, height, params, prior_focal_length) "
               "VALUES (1, 1, 640, 480, NULL, 0)");
    // Ids out of name order, so a pair's rows must be swapped for some pairs.
    db.execute("INSERT INTO images (image_id, name, camera_id) VALUES (5, 'a.png', 1), (2, 'b.png', 1), "
               "(9, 'sub/c.png', 1)");
  }

  static std::vector<Keypoint> points(int count) {
    std::vector<Keypoint> keypoints;
    for (int i = 0; i < count; ++i) keypoints.push_back({.x = 10.5f + i, .y = 20.25f + 2 * i, .scale = 3});
    return keypoints;
  }

  std::map<std::string, std::vector<Keypoint>> keypoints_ = {
      {"a.png", points(3)}, {"b.png", points(4)}, {"sub/c.png", points(5)}};
  fs::path dir_, database_;
};

TEST_F(ColmapDatabaseTest, KeypointsAndMatchesReadBackWithColmapPairIds) {
  const std::vector<ColmapPairMatches> pairs = {
      {"a.png", "b.png", {{0, 3, 0.9f}, {2, 1, 0.5f}}},      // a has id 5 > b's 2: stored (b, a)
      {"a.png", "sub/c.png", {{1, 4, 0.7f}}},                // 5 < 9: stored as given
      {"sub/c.png", "b.png", {}},                             // no matches: no row
  };
  write_colmap_keypoints_and_matches(database_, keypoints_, pairs);

  EXPECT_EQ(read_colmap_image_ids(database_),
            (std::map<std::string, int64_t>{{"a.png", 5}, {"b.png", 2}, {"sub/c.png", 9}}));
  const ColmapDatabaseSummary summary = read_colmap_database_summary(database_);
  EXPECT_EQ(summary.images, 3);
  EXPECT_EQ(summary.cameras, 1);
  EXPECT_EQ(summary.keypoints, 12);
  EXPECT_EQ(summary.matched_pairs, 2);
  EXPECT_EQ(summary.matches, 3);
  EXPECT_EQ(summary.verified_pairs, 0);

  SqliteDatabase db(database_, SqliteDatabase::Mode::kReadOnly);
  SqliteStatement pair_ids = db.prepare("SELECT pair_id FROM matches ORDER BY pair_id");
  std::vector<int64_t> ids;
  while (pair_ids.step()) ids.push_back(pair_ids.column_int(0));
  EXPECT_EQ(ids, (std::vector<int64_t>{int64_t{2} * 2147483647 + 5, int64_t{5} * 2147483647 + 9}));
  // Rows list the keypoint of the smaller image id first.
  EXPECT_EQ(read_colmap_matches(database_, 5, 2), (std::vector<std::pair<uint32_t, uint32_t>>{{3, 0}, {1, 2}}));
  EXPECT_EQ(read_colmap_matches(database_, 9, 5), (std::vector<std::pair<uint32_t, uint32_t>>{{1, 4}}));
  EXPECT_TRUE(read_colmap_matches(database_, 2, 9).empty());

  // Keypoints: 2-column float32 rows, positions exactly as given.
  SqliteStatement keypoints = db.prepare("SELECT rows, cols, data FROM keypoints WHERE image_id = 9");
  ASSERT_TRUE(keypoints.step());
  EXPECT_EQ(keypoints.column_int(0), 5);
  EXPECT_EQ(keypoints.column_int(1), 2);
  const std::string data = keypoints.column_blob(2);
  ASSERT_EQ(data.size(), 5 * 2 * sizeof(float));
  float last[2];
  std::memcpy(last, data.data() + 4 * 2 * sizeof(float), sizeof(last));
  EXPECT_EQ(last[0], 14.5f);
  EXPECT_EQ(last[1], 28.25f);
}

TEST_F(ColmapDatabaseTest, BadInputWritesNothing) {
  const std::vector<ColmapPairMatches> good = {{"a.png", "b.png", {{0, 3, 1}}}};
  std::string message = error_of([&] {
    write_colmap_keypoints_and_matches(database_, keypoints_, {{"a.png", "b.png", {{3, 0, 1}}}});
  });
  EXPECT_NE(message.find("pair a.png b.png"), std::string::npos) << message;
  message = error_of([&] {
    write_colmap_keypoints_and_matches(database_, keypoints_, {good[0], {"b.png", "a.png", {{0, 0, 1}}}});
  });
  EXPECT_NE(message.find("given twice"), std::string::npos) << message;
  message = error_of([&] { write_colmap_keypoints_and_matches(database_, {{"d.png", points(2)}}, {}); });
  EXPECT_NE(message.find("no image named 'd.png'"), std::string::npos) << message;
  message = error_of([&] { write_colmap_keypoints_and_matches(database_, keypoints_, {{"a.png", "a.png", {}}}); });
  EXPECT_NE(message.find("paired with itself"), std::string::npos) << message;
  // Each failure rolled back the keypoints it had written.
  const ColmapDatabaseSummary summary = read_colmap_database_summary(database_);
  EXPECT_EQ(summary.keypoints, 0);
  EXPECT_EQ(summary.matched_pairs, 0);

  const fs::path not_colmap = dir_ / "other.db";
  SqliteDatabase(not_colmap, SqliteDatabase::Mode::kCreate).execute("CREATE TABLE t (x INTEGER)");
  message = error_of([&] { read_colmap_database_summary(not_colmap); });
  EXPECT_NE(message.find("not a COLMAP database (no table 'images')"), std::string::npos) << message;
}

}  // namespace
}  // namespace obscura
