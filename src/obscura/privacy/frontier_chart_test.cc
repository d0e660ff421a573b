#include "obscura/privacy/frontier_chart.h"

#include <gtest/gtest.h>

#include "obscura/testing/testing.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

nlohmann::json method(const std::string& name, double words, int recalled, int found) {
  return {{"name", name},
          {"text", {{"exact_fraction", 0.5}}},
          {"text_calibrated", {{"exact_fraction", words}}},
          {"objects", {{"person", {{"original", found}, {"recalled", recalled}}}, {"face", {{"original", found}, {"recalled", 0}}}}}};
}

TEST(FrontierChart, JoinsRecallFilesAndMetricsWithThePrivacyReport) {
  const fs::path dir = fs::temp_directory_path() / "obscura_frontier_test";
  fs::remove_all(dir);
  fs::create_directories(dir / "eval-borders");
  write_file_atomic(dir / "eval-borders/metrics.json", R"({"recall": {"0.05m_1deg": 0.8, "0.25m_2deg": 0.9, "1m_5deg": 0.95}})");
  write_file_atomic(dir / "recall.json", R"json({"schemes": {
      "segment(render=borders)": {"metrics": "eval-borders/metrics.json"},
      "original": {"recall": {"0.25m_2deg": 1.0, "0.05m_1deg": 1.0}, "source": "docs/accuracy.md"},
      "not measured": {"recall": {"0.25m_2deg": 0.1, "0.05m_1deg": 0.0}}}})json");
  const auto recall = read_scheme_recall(dir / "recall.json");
  ASSERT_EQ(recall.size(), 3u);
  EXPECT_DOUBLE_EQ(recall.at("segment(render=borders)").fine, 0.8);
  EXPECT_EQ(recall.at("original").source, "docs/accuracy.md");

  const nlohmann::json privacy = {{"methods", {method("original", 0.95, 4, 4), method("blur", 0.1, 1, 4),
                                               method("segment(render=borders)", 0.02, 0, 4)}}};
  const std::vector<FrontierPoint> points = frontier_points(privacy, recall);
  ASSERT_EQ(points.size(), 2u);  // blur has no recall; "not measured" is not in the report
  EXPECT_EQ(points[0].scheme, "original");
  EXPECT_DOUBLE_EQ(points[0].words_read, 0.95);
  EXPECT_DOUBLE_EQ(points[0].objects_found, 0.5);  // 4 of 8 objects
  EXPECT_DOUBLE_EQ(points[1].recall.coarse, 0.9);

  const std::string svg = frontier_svg(points);
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  // Two panels, each with one filled and one hollow marker per scheme.
  size_t circles = 0;
  for (size_t at = svg.find("<circle"); at != std::string::npos; at = svg.find("<circle", at + 1)) ++circles;
  EXPECT_EQ(circles, 2 * 2 * points.size() + 2);  // + the legend's two
  EXPECT_NE(svg.find("segment(render=borders)"), std::string::npos);
  fs::remove_all(dir);
}

TEST(FrontierChart, BadRecallFilesNameTheField) {
  const fs::path dir = fs::temp_directory_path() / "obscura_frontier_bad";
  fs::create_directories(dir);
  const auto message = [&](const std::string& text) {
    write_file_atomic(dir / "recall.json", text);
    try {
      read_scheme_recall(dir / "recall.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("{").find("not valid JSON"), std::string::npos);
  EXPECT_NE(message(R"({"methods": {}})").find("\"schemes\""), std::string::npos);
  EXPECT_NE(message(R"({"schemes": {"a": {"recall": {"0.25m_2deg": 0.5}}}})").find("0.05m_1deg"), std::string::npos);
  EXPECT_NE(message(R"({"schemes": {"a": {"recall": {"0.25m_2deg": 1.5, "0.05m_1deg": 0}}}})").find("[0, 1]"),
            std::string::npos);
  EXPECT_NE(message(R"({"schemes": {"a": {"metrics": "missing/metrics.json"}}})").find("not found"), std::string::npos);
  EXPECT_THROW(frontier_points(nlohmann::json::object(), {}), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace obscura
