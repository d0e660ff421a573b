#include "obscura/eval/confidence_calibration.h"

#include <gtest/gtest.h>

#include "obscura/util/error.h"

namespace obscura {
namespace {

QueryOutcome outcome(const std::string& name, double position_m) {
  QueryOutcome o;
  o.name = name;
  o.localized = std::isfinite(position_m);
  o.position_error_m = position_m;
  o.orientation_error_deg = o.localized ? 0.1 : std::numeric_limits<double>::infinity();
  return o;
}

TEST(ConfidenceCalibration, RecallAmongTheMostConfidentFirst) {
  const double inf = std::numeric_limits<double>::infinity();
  // Confident and right, confident and wrong at 5 cm but right at 25 cm, unsure and
  // wrong, not localized.
  const std::vector<QueryOutcome> outcomes = {outcome("d", inf), outcome("a", 0.01), outcome("c", 2.0),
                                              outcome("b", 0.1), outcome("e", 0.02)};
  const std::vector<double> confidences = {0.0, 0.9, 0.2, 0.8, 0.8};
  const ConfidenceCurve curve = confidence_curve(outcomes, confidences, parse_thresholds("0.05,1;0.25,2"));
  ASSERT_EQ(curve.kept_share.size(), 5u);
  // Order: a (0.9), then b and e (0.8, by name), c, d.
  EXPECT_EQ(curve.min_confidence, (std::vector<double>{0.9, 0.8, 0.8, 0.2, 0.0}));
  EXPECT_EQ(curve.recall[0], (std::vector<double>{1.0, 0.5, 2.0 / 3, 0.5, 0.4}));
  EXPECT_EQ(curve.recall[1], (std::vector<double>{1.0, 1.0, 1.0, 0.75, 0.6}));
  EXPECT_DOUBLE_EQ(curve.kept_share[1], 0.4);
  // The 80 % most confident are 4 of 5.
  EXPECT_EQ(recall_of_most_confident(curve, 0.8), (std::vector<double>{0.5, 0.75}));
  EXPECT_EQ(recall_of_most_confident(curve, 1.0), (std::vector<double>{0.4, 0.6}));

  const nlohmann::json json = confidence_calibration_json(curve);
  EXPECT_EQ(json["recall_of_most_confident_80"]["0.05m_1deg"], 0.5);
  EXPECT_EQ(json["recall_all"]["0.25m_2deg"], 0.6);
  EXPECT_EQ(json["curve"].size(), 5u);
  const std::string svg = confidence_curve_svg(curve);
  EXPECT_EQ(svg.find("<svg"), 0u);
  EXPECT_NE(svg.find("recall 0.25 m, 2"), std::string::npos);
}

TEST(ConfidenceCalibration, NoQueriesGiveNoCalibrationAndSizesMustAgree) {
  const ConfidenceCurve empty = confidence_curve({}, {}, parse_thresholds("0.05,1"));
  EXPECT_TRUE(confidence_calibration_json(empty).is_null());
  EXPECT_TRUE(recall_of_most_confident(empty, 0.8).empty());
  EXPECT_THROW(confidence_curve({outcome("a", 0.01)}, {}, parse_thresholds("0.05,1")), Error);
}

}  // namespace
}  // namespace obscura
