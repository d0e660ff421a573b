#include "obscura/eval/report.h"

#include <gtest/gtest.h>

namespace obscura {
namespace {

TEST(Report, CurveReachesTheFractionOfFiniteErrors) {
  const std::string svg = cumulative_curve_svg({0.01, 0.1, std::numeric_limits<double>::infinity(), 1.0}, 1e-3, 10,
                                               "m");
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("<polyline"), std::string::npos);
  // Three of four errors are finite: the curve ends at 0.75, i.e. y = 15 + 200 * 0.25.
  EXPECT_NE(svg.find("405.0,65.0\""), std::string::npos) << svg;
}

TEST(Report, EscapesNamesAndListsFailures) {
  ReportInput input;
  input.title = "fountain <test>";
  input.config = {{"solver", "e5p1"}};
  input.outcomes = {QueryOutcome{"a&b.jpg", false}, QueryOutcome{"c.jpg", true, 0.01, 0.2, 5}};
  input.reasons = {"too few matches", ""};
  input.summary = summarize(input.outcomes, parse_thresholds("0.05,1"));
  input.tables.push_back({"Bandwidth", {"encoding", "bytes"}, {{"bilevel-png", "65000"}}});
  input.charts.push_back({"Confidence", "<svg id=\"chart\"></svg>", "recall < kept"});
  const std::string html = render_report_html(input);
  EXPECT_NE(html.find("<h2>Confidence</h2>\n<div><svg id=\"chart\"></svg></div>\n<p>recall &lt; kept</p>"),
            std::string::npos);
  EXPECT_NE(html.find("fountain &lt;test&gt;"), std::string::npos);
  EXPECT_NE(html.find("a&amp;b.jpg"), std::string::npos);
  EXPECT_NE(html.find("too few matches"), std::string::npos);
  EXPECT_NE(html.find("<td>0.500</td>"), std::string::npos);
  EXPECT_NE(html.find("bilevel-png"), std::string::npos);
  EXPECT_EQ(html.find("<script"), std::string::npos);
}

}  // namespace
}  // namespace obscura
