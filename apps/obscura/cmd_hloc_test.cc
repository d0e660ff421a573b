// hloc files from the command line: features, matches, pairs and global descriptors
// written with h5py the way hloc writes them, imported by `map build`, `localize`, `eval`.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_support.h"
#include "obscura/io/colmap_model.h"
#include "obscura/io/pose_file.h"
#include "obscura/testing/hloc_files.h"
#include "obscura/testing/process.h"
#include "obscura/testing/scenes.h"
#include "obscura/testing/small_maps.h"
#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;
using testing::run_command;
using testing::shell_quote;

const std::vector<std::string> kImages = {"0003.jpg", "0004.jpg", "0005.jpg", "0006.jpg"};

class HlocCliTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (testing::shared_data_dir().empty() || !testing::h5py_available()) return;
    dir_ = testing::temp_dir("hloc_cli");
    testing::write_model_subset(testing::fountain_dir() / "sparse", kImages, dir_ / "model");
    testing::write_hloc_like_files(testing::fountain_dir() / "images", dir_ / "hloc", kImages);
  }

  void SetUp() override {
    OBSCURA_REQUIRE_DATA();
    OBSCURA_REQUIRE_H5PY();
    cli_ = shell_quote(testing::cli_path().string()) + " -q";
    scene_ = " --images " + shell_quote((testing::fountain_dir() / "images").string()) + " --model " +
             shell_quote((dir_ / "model").string()) + " --obfuscation original";
  }

  static std::string file(const char* name) { return shell_quote((dir_ / "hloc" / name).string()); }
  static nlohmann::json metrics(const fs::path& out) { return nlohmann::json::parse(read_file(out / "metrics.json")); }

  static fs::path dir_;
  std::string cli_, scene_;
};
fs::path HlocCliTest::dir_;

TEST_F(HlocCliTest, EvalWithImportedSuperPointLikeFeaturesAndLightGlueLikeMatches) {
  const fs::path out = dir_ / "eval_matches";
  const auto run = run_command(cli_ + " eval" + scene_ + " --features hloc:" + file("feats-superpoint-like.h5") +
                               " --matches " + file("matches-lightglue-like.h5") + " --pairs " + file("pairs.txt") +
                               " --retrieval none --out " + shell_quote(out.string()) + " 2>&1");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json m = metrics(out);
  EXPECT_EQ(m["queries"], 4);
  EXPECT_EQ(m["localized"], 4) << m.dump(1);
  EXPECT_LT(m["median_position_error_m"].get<double>(), 0.05) << m.dump(1);
  EXPECT_LT(m["median_orientation_error_deg"].get<double>(), 0.5) << m.dump(1);
  EXPECT_EQ(m["config"]["features"]["extractor"], "hloc");
  EXPECT_EQ(m["config"]["imported"]["pairs"], (dir_ / "hloc" / "pairs.txt").string());
  // 0005-0006 is not in matches.h5: those references are unmatched, not an error.
  const nlohmann::json details = nlohmann::json::parse(read_file(out / "details.json"));
  for (const nlohmann::json& query : details) {
    if (query["name"] != "0005.jpg" && query["name"] != "0006.jpg") continue;
    for (const nlohmann::json& reference : query["references"]) {
      EXPECT_NE(reference["name"], query["name"] == "0005.jpg" ? "0006.jpg" : "0005.jpg") << query.dump(1);
    }
  }
}

TEST_F(HlocCliTest, EvalWithImportedFeaturesMatchedHereAndImportedRetrieval) {
  const fs::path out = dir_ / "eval_retrieval";
  const auto run = run_command(cli_ + " eval" + scene_ + " --features hloc:" + file("feats-superpoint-like.h5") +
                               " --retrieval hloc:" + file("global-like.h5") + " --top-k 2 --out " +
                               shell_quote(out.string()) + " 2>&1");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const nlohmann::json m = metrics(out);
  EXPECT_GE(m["localized"].get<int>(), 3) << m.dump(1);
  EXPECT_LT(m["median_position_error_m"].get<double>(), 0.05) << m.dump(1);
  const nlohmann::json details = nlohmann::json::parse(read_file(out / "details.json"));
  for (const nlohmann::json& query : details) EXPECT_LE(query["references"].size(), 2u) << query.dump(1);
}

TEST_F(HlocCliTest, LocalizeAListWithImportedFeaturesAndMatchesAndRefuseMismatchedKinds) {
  const fs::path map = dir_ / "imported.obscura";
  testing::write_model_subset(testing::fountain_dir() / "sparse", {"0003.jpg", "0004.jpg", "0006.jpg"},
                              dir_ / "references");
  const std::string features = " --features hloc:" + file("feats-superpoint-like.h5");
  auto run = run_command(cli_ + " map build --images " + shell_quote((testing::fountain_dir() / "images").string()) +
                         " --model " + shell_quote((dir_ / "references").string()) + features +
                         " --retrieval none --out " + shell_quote(map.string()) + " 2>&1");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const ColmapModel model = read_colmap_model(dir_ / "model");
  const ColmapImage& query = *model.find_image("0005.jpg");
  write_file_atomic(dir_ / "queries.txt", "0005.jpg " + model.camera_of(query).to_string() + "\n");
  const std::string list = cli_ + " localize --map " + shell_quote(map.string()) + " --images " +
                           shell_quote((testing::fountain_dir() / "images").string()) + " --queries " +
                           shell_quote((dir_ / "queries.txt").string()) + " --out " +
                           shell_quote((dir_ / "results.txt").string());
  run = run_command(list + features + " --matches " + file("matches-lightglue-like.h5") + " --pairs " +
                    file("pairs.txt") + " 2>&1");
  ASSERT_EQ(run.exit_code, 0) << run.output;
  const std::vector<NamedPose> poses = read_pose_file(dir_ / "results.txt");
  ASSERT_EQ(poses.size(), 1u) << run.output;
  EXPECT_LT(center_distance(poses[0].cam_from_world, query.cam_from_world), 0.05);

  // The map's features were imported: a query must bring the same kind.
  run = run_command(list + " 2>&1");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("the map's features were imported (hloc:feats-superpoint-like:256xfloat32)"),
            std::string::npos)
      << run.output;
  // A reference without features in the file stops the build before any work.
  run = run_command(cli_ + " map build" + scene_ + " --features hloc:" + file("global-like.h5") +
                    " --retrieval none --out " + shell_quote((dir_ / "bad.obscura").string()) + " 2>&1");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("no image group holds 'keypoints'"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(dir_ / "bad.obscura"));
  // A map of extracted SIFT cannot take imported features.
  run = run_command(cli_ + " localize --map " + shell_quote(testing::small_fountain().map("original").string()) +
                    " --images " + shell_quote((testing::fountain_dir() / "images").string()) + " --queries " +
                    shell_quote((dir_ / "queries.txt").string()) + " --out " +
                    shell_quote((dir_ / "sift_results.txt").string()) + features + " 2>&1");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("these features are hloc:feats-superpoint-like:256xfloat32, the map's are sift:"),
            std::string::npos)
      << run.output;
  EXPECT_FALSE(fs::exists(dir_ / "sift_results.txt"));
}

}  // namespace
}  // namespace obscura
