// End to end through the CLI: map build, localize, eval, eval merge on a fountain-P11 subset.

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "obscura/io/colmap_model.h"
#include "obscura/io/image_codec.h"
#include "obscura/io/pose_file.h"
#include "obscura/map/map_database.h"
#include "obscura/testing/process.h"
#include "obscura/testing/scenes.h"
#include "cli_test_support.h"
#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"

namespace obscura {
namespace {
namespace fs = std::filesystem;
using testing::run_command;
using testing::shell_quote;

class EvalCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    OBSCURA_REQUIRE_DATA();
    OBSCURA_REQUIRE_MODELS();
    dir_ = testing::temp_dir("eval_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    testing::write_model_subset(testing::fountain_dir() / "sparse", {"0003.jpg", "0004.jpg", "0005.jpg", "0006.jpg"},
                                dir_ / "model");
    cli_ = shell_quote(testing::cli_path().string()) + " -q --models-dir " +
           shell_quote(testing::shared_models_dir().string());
    scene_ = " --images " + shell_quote((testing::fountain_dir() / "images").string()) + " --model " +
             shell_quote((dir_ / "model").string()) + " --feature-set max_size=800 --retrieval-set clusters=16";
  }

  nlohmann::json metrics(const fs::path& out, const char* file = "metrics.json") {
    return nlohmann::json::parse(read_file(out / file));
  }

  fs::path dir_;
  std::string cli_, scene_;
};

TEST_F(EvalCliTest, LeaveOneOutWritesResultsMetricsAndReport) {
  const fs::path out = dir_ / "lt";
  const auto run = run_command(cli_ + " eval" + scene_ + " --obfuscation original --solver lt --jobs 2 --out " +
                               shell_quote(out.string()));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("original / lt"), std::string::npos) << run.output;

  const nlohmann::json m = metrics(out);
  std::vector<std::string> keys;
  for (const auto& [key, value] : m.items()) keys.push_back(key);
  // Exactly the documented keys; bandwidth goes to its own file.
  EXPECT_EQ(keys, (std::vector<std::string>{"config", "localized", "median_orientation_error_deg",
                                            "median_position_error_m", "per_query", "queries", "recall"}));
  EXPECT_FALSE(fs::exists(out / "refinement.json"));
  // Original photos: colour, so no bilevel encodings; JPEG q80 is far smaller than PNG.
  const nlohmann::json bandwidth = metrics(out, "bandwidth.json");
  EXPECT_EQ(bandwidth["queries"], 4);
  EXPECT_TRUE(bandwidth["mean_query_bytes"]["bilevel_png"].is_null());
  EXPECT_LT(3 * bandwidth["mean_query_bytes"]["jpg_q80"].get<double>(), bandwidth["mean_query_bytes"]["png"].get<double>());
  EXPECT_GT(bandwidth["map_bytes_per_reference"]["images"].get<double>(), 100000);
  EXPECT_EQ(bandwidth["map_bytes_per_reference"]["labels"].get<double>(), 0);
  EXPECT_EQ(bandwidth["features_1000"]["sift"]["bytes"], 260000);
  // Retrieval judged by the true camera centres: with three references per query, the
  // nearest is always among the top 3, and the table says so.
  const nlohmann::json retrieval = metrics(out, "retrieval.json");
  EXPECT_EQ(retrieval["queries"], 4);
  EXPECT_EQ(retrieval["nearest_in_top3"], 4);
  EXPECT_NE(run.output.find("retrieval: nearest-centre reference first for"), std::string::npos) << run.output;
  // Matching judged by the true poses: the photos' matches are mostly right, well above
  // chance, so no query is a matching failure.
  const nlohmann::json matching = metrics(out, "matching.json");
  EXPECT_EQ(matching["queries"], 4);
  EXPECT_TRUE(matching["matching_failures"].empty()) << matching.dump(2);
  EXPECT_NE(run.output.find("matching: 0/4 queries have no reference with 12 matches"), std::string::npos) << run.output;
  for (const nlohmann::json& query : metrics(out, "details.json")) {
    for (const nlohmann::json& reference : query["references"]) {
      EXPECT_GT(reference["true_matches"].get<int>(), reference["matches"].get<int>() / 2) << reference.dump();
      EXPECT_LT(reference["chance_matches"].get<double>(), 0.1 * reference["matches"].get<int>()) << reference.dump();
    }
  }
  // Every localized pose carries its covariance, judged by the true centre.
  const nlohmann::json uncertainty = metrics(out, "uncertainty.json");
  EXPECT_EQ(uncertainty["poses"], m["localized"]);
  EXPECT_GT(uncertainty["median_mahalanobis2"].get<double>(), 0);
  EXPECT_NE(run.output.find("uncertainty: the 95% ellipsoids of"), std::string::npos) << run.output;
  for (const nlohmann::json& query : metrics(out, "details.json")) {
    if (!query.contains("confidence")) continue;  // not localized
    EXPECT_GT(query["uncertainty"]["position_sigma"].get<double>(), 0) << query.dump();
    EXPECT_GE(query["uncertainty_error"]["position_mahalanobis2"].get<double>(), 0) << query.dump();
  }
  EXPECT_EQ(m["queries"], 4);
  // Four views spanning 3 m of the facade: every query localizes to a few centimetres.
  EXPECT_GE(m["recall"]["0.05m_1deg"].get<double>(), 0.75) << m.dump(2);
  EXPECT_EQ(m["per_query"].size(), 4u);
  EXPECT_EQ(read_pose_file(out / "results.txt").size(), static_cast<size_t>(m["localized"].get<int>()));
  const std::string report = read_file(out / "report.html");
  EXPECT_NE(report.find("<svg"), std::string::npos);
  EXPECT_NE(report.find("data:image/jpeg;base64,"), std::string::npos);
  EXPECT_NE(report.find("Pose uncertainty"), std::string::npos);

  // The page renders in a real browser without console errors.
  if (!fs::exists("/usr/bin/chromium")) GTEST_SKIP() << "chromium not installed: report not rendered";
  const auto shot = run_command(shell_quote((fs::path(OBSCURA_SOURCE_DIR) / "scripts/screenshot_report.sh").string()) +
                                " " + shell_quote((out / "report.html").string()) + " " +
                                shell_quote((out / "report.png").string()));
  EXPECT_EQ(shot.exit_code, 0) << shot.output;
  EXPECT_GT(fs::file_size(out / "report.png"), 10000u);
}

// Segment borders with --refine segments: one run reports accuracy with and without the
// refinement (same RANSAC, same queries), the bilevel sizes and the stored label maps.
TEST_F(EvalCliTest, SegmentRefinementIsComparedAndBandwidthReported) {
  const fs::path out = dir_ / "segment";
  const auto run = run_command(cli_ + " eval" + scene_ + " --obfuscation segment --refine segments --jobs 2 --out " +
                               shell_quote(out.string()));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("--refine segments over the same queries"), std::string::npos) << run.output;
  EXPECT_NE(run.output.find("bytes/query: bilevel_png"), std::string::npos) << run.output;
  const nlohmann::json m = metrics(out);
  const nlohmann::json refinement = metrics(out, "refinement.json");
  const nlohmann::json bandwidth = metrics(out, "bandwidth.json");
  EXPECT_EQ(refinement["method"], "segments");
  EXPECT_EQ(refinement["with"]["queries"], 4);
  EXPECT_EQ(refinement["with"]["localized"], refinement["without"]["localized"]);
  EXPECT_EQ(refinement["with"]["median_position_error_m"], m["median_position_error_m"]);
  EXPECT_GE(refinement["applied"].get<int>(), 1) << refinement.dump(2);
  const nlohmann::json& bytes = bandwidth["mean_query_bytes"];
  // Borders are two-valued: a bit per pixel beats every 8-bit encoding.
  ASSERT_TRUE(bytes["bilevel_png"].is_number()) << bytes.dump();
  EXPECT_LT(bytes["bilevel_png"].get<double>(), bytes["png"].get<double>());
  EXPECT_LT(bytes["pbm_zst"].get<double>(), bytes["jpg_q80"].get<double>());
  EXPECT_GT(bandwidth["map_bytes_per_reference"]["labels"].get<double>(), 0);
  const std::string report = read_file(out / "report.html");
  EXPECT_NE(report.find("Pose refinement (segments)"), std::string::npos);
  EXPECT_NE(report.find("Bandwidth"), std::string::npos);

  // eval merge keeps both summaries.
  const auto merged = run_command(cli_ + " eval merge --out " + shell_quote((dir_ / "merged").string()) + " " +
                                  shell_quote(out.string()));
  ASSERT_EQ(merged.exit_code, 0) << merged.output;
  EXPECT_EQ(metrics(dir_ / "merged", "refinement.json"), refinement);
  EXPECT_EQ(metrics(dir_ / "merged", "bandwidth.json"), bandwidth);
  EXPECT_EQ(metrics(dir_ / "merged", "matching.json"), metrics(out, "matching.json"));
  EXPECT_NE(read_file(dir_ / "merged" / "report.html").find("Matching judged by the true poses"), std::string::npos);
}

// A track check asking for more points than any query has rejects every pose; eval judges
// those poses by the truth, and here they are right: the check, not matching, lost them.
TEST_F(EvalCliTest, PosesTheTrackCheckRejectedAreJudgedByTheTruth) {
  const fs::path out = dir_ / "rejected";
  const auto run = run_command(cli_ + " eval" + scene_ + " --obfuscation canny --solver e5p1 --e5p1-min-tracks 100000 " +
                               "--jobs 2 --out " + shell_quote(out.string()));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(metrics(out)["localized"], 0);
  int judged = 0;
  for (const nlohmann::json& query : metrics(out, "details.json")) {
    if (!query.contains("rejected_pose_error")) continue;
    ++judged;
    EXPECT_LT(query["rejected_pose_error"]["position_error_m"].get<double>(), 0.25) << query.dump();
  }
  EXPECT_GE(judged, 3);
  const nlohmann::json matching = metrics(out, "matching.json");
  EXPECT_TRUE(matching["matching_failures"].empty()) << matching.dump(2);
  EXPECT_EQ(matching["matchable_rejected"]["0.25m_2deg"], judged) << matching.dump(2);
  EXPECT_EQ(matching["matchable_localized"]["0.25m_2deg"], 0);
}

// --map-model takes the map's poses from another model than the one queries are scored on.
TEST_F(EvalCliTest, MapModelProvidesTheReferencePoses) {
  ColmapModel moved = read_colmap_model(dir_ / "model");
  for (auto& [id, image] : moved.images) {
    if (image.name != "0005.jpg") continue;
    image.cam_from_world = Rigid3d::from_center(image.cam_from_world.rotation_matrix(),
                                                image.cam_from_world.center() + Eigen::Vector3d(0.4, 0, 0));
  }
  write_colmap_text(moved, dir_ / "map_model");
  write_file_atomic(dir_ / "queries.txt", "0004.jpg\n");  // one query keeps the test short
  const std::string protocol = " --protocol " + shell_quote("list:" + (dir_ / "queries.txt").string());
  const fs::path out = dir_ / "map_model_eval";
  const auto run = run_command(cli_ + " eval" + scene_ + protocol + " --obfuscation original --map-model " +
                               shell_quote((dir_ / "map_model").string()) + " --out " + shell_quote(out.string()));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(metrics(out)["config"]["map_model"], (dir_ / "map_model").string());
  MapDatabase map = MapDatabase::open(out / "map.obscura");
  const auto reference = map.read_reference("0005.jpg", false);
  ASSERT_TRUE(reference.has_value());
  EXPECT_LT(center_distance(reference->cam_from_world, moved.find_image("0005.jpg")->cam_from_world), 1e-9);

  // Run again with the ground truth as the map model: the moved map is not reused.
  const auto again =
      run_command(cli_ + " eval" + scene_ + protocol + " --obfuscation original --out " + shell_quote(out.string()));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  MapDatabase rebuilt = MapDatabase::open(out / "map.obscura");
  const ColmapModel truth = read_colmap_model(dir_ / "model");
  EXPECT_LT(center_distance(rebuilt.read_reference("0005.jpg", false)->cam_from_world,
                            truth.find_image("0005.jpg")->cam_from_world),
            1e-9);
}

// The shards share the whole run's map through --map; a run with other settings is refused
// and leaves that map alone.
TEST_F(EvalCliTest, ShardsMergeToTheUnshardedResult) {
  const fs::path shared_map = dir_ / "maps" / "canny.obscura";
  const std::string common = cli_ + " eval" + scene_ + " --map " + shell_quote(shared_map.string()) +
                             " --obfuscation canny --solver e5p1 --seed 4";
  ASSERT_EQ(run_command(common + " --out " + shell_quote((dir_ / "whole").string())).exit_code, 0);
  ASSERT_TRUE(fs::exists(shared_map));
  EXPECT_FALSE(fs::exists(dir_ / "whole" / "map.obscura"));
  const auto built_at = fs::last_write_time(shared_map);
  for (int i = 0; i < 2; ++i) {
    std::string shard = "s";
    shard += std::to_string(i);  // one step: GCC 12 misreads "s" + to_string() as an overlapping copy
    const auto run = run_command(common + " --shard " + std::to_string(i) + "/2 --out " +
                                 shell_quote((dir_ / shard).string()));
    ASSERT_EQ(run.exit_code, 0) << run.output;
  }
  EXPECT_EQ(fs::last_write_time(shared_map), built_at) << "reused, not rebuilt";
  const auto other = run_command(cli_ + " eval" + scene_ + " --map " + shell_quote(shared_map.string()) +
                                 " --obfuscation original --out " + shell_quote((dir_ / "other").string()));
  EXPECT_NE(other.exit_code, 0);
  EXPECT_NE(other.output.find(shared_map.string() + ": this map was built with other settings"), std::string::npos)
      << other.output;
  EXPECT_EQ(fs::last_write_time(shared_map), built_at);
  const auto merged = run_command(cli_ + " eval merge --out " + shell_quote((dir_ / "merged").string()) + " " +
                                  shell_quote((dir_ / "s0").string()) + " " + shell_quote((dir_ / "s1").string()));
  ASSERT_EQ(merged.exit_code, 0) << merged.output;
  const nlohmann::json whole = metrics(dir_ / "whole"), joined = metrics(dir_ / "merged");
  EXPECT_EQ(joined["recall"], whole["recall"]);
  ASSERT_EQ(joined["per_query"].size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(joined["per_query"][i]["name"], whole["per_query"][i]["name"]);
    EXPECT_EQ(joined["per_query"][i]["position_error_m"], whole["per_query"][i]["position_error_m"]);
  }
  const auto whole_poses = read_pose_file(dir_ / "whole" / "results.txt");
  const auto merged_poses = read_pose_file(dir_ / "merged" / "results.txt");
  ASSERT_EQ(whole_poses.size(), merged_poses.size());
  for (size_t i = 0; i < whole_poses.size(); ++i) {
    EXPECT_EQ(whole_poses[i].name, merged_poses[i].name);
    EXPECT_EQ(whole_poses[i].cam_from_world.translation, merged_poses[i].cam_from_world.translation);
  }
}

TEST_F(EvalCliTest, LocalizeReportsPosesAndFailuresWithExitCodes) {
  const fs::path map = dir_ / "map.obscura";
  auto run = run_command(cli_ + " map build" + scene_ + " --obfuscation original --out " + shell_quote(map.string()));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  run = run_command(cli_ + " map info --json " + shell_quote(map.string()));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(nlohmann::json::parse(run.output)["references"], 4);

  const std::string camera = " --camera 'PINHOLE 1536 1024 1379.74 1382.08 760.595 503.655'";
  const std::string image = shell_quote((testing::fountain_dir() / "images" / "0004.jpg").string());
  run = run_command(cli_ + " localize --map " + shell_quote(map.string()) + " --image " + image + camera);
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_EQ(run.output.rfind("0004.jpg ", 0), 0u) << run.output;

  // A blank query cannot match: exit code 3 and the reason.
  const fs::path blank = dir_ / "blank.png";
  write_image(blank, cv::Mat(1024, 1536, CV_8UC3, cv::Scalar(128, 128, 128)), ImageFormat::png);
  run = run_command(cli_ + " localize --json --map " + shell_quote(map.string()) + " --image " +
                    shell_quote(blank.string()) + camera);
  EXPECT_EQ(run.exit_code, 3) << run.output;
  EXPECT_FALSE(nlohmann::json::parse(run.output)["localized"].get<bool>());

  run = run_command(cli_ + " localize --map " + shell_quote(map.string()) + " --image " + image +
                    " --camera 'PINHOLE 1536 1024 1379.74'");
  EXPECT_EQ(run.exit_code, 1) << run.output;
  EXPECT_NE(run.output.find("expected 4 parameters"), std::string::npos) << run.output;
  run = run_command(cli_ + " localize --map " + shell_quote((dir_ / "absent.obscura").string()) + " --image " + image +
                    camera);
  EXPECT_EQ(run.exit_code, 1) << run.output;
  run = run_command(cli_ + " localize --map " + shell_quote(map.string()));
  EXPECT_EQ(run.exit_code, 2) << run.output;
}

}  // namespace
}  // namespace obscura
