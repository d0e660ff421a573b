#include "obscura/eval/confidence_calibration.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <fmt/format.h>

#include "obscura/eval/report.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

bool within(const QueryOutcome& outcome, const RecallThreshold& threshold) {
  return outcome.localized && outcome.position_error_m <= threshold.position_m &&
         outcome.orientation_error_deg <= threshold.orientation_deg;
}

}  // namespace

ConfidenceCurve confidence_curve(const std::vector<QueryOutcome>& outcomes, const std::vector<double>& confidences,
                                 const std::vector<RecallThreshold>& thresholds) {
  if (confidences.size() != outcomes.size()) {
    fail("confidence_curve: {} confidences for {} queries", confidences.size(), outcomes.size());
  }
  std::vector<size_t> order(outcomes.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    if (confidences[a] != confidences[b]) return confidences[a] > confidences[b];
    return outcomes[a].name < outcomes[b].name;
  });
  ConfidenceCurve curve;
  curve.thresholds = thresholds;
  curve.recall.assign(thresholds.size(), {});
  std::vector<int> correct(thresholds.size(), 0);
  for (size_t k = 0; k < order.size(); ++k) {
    const size_t i = order[k];
    curve.kept_share.push_back(static_cast<double>(k + 1) / order.size());
    curve.min_confidence.push_back(confidences[i]);
    for (size_t t = 0; t < thresholds.size(); ++t) {
      correct[t] += within(outcomes[i], thresholds[t]);
      curve.recall[t].push_back(static_cast<double>(correct[t]) / (k + 1));
    }
  }
  return curve;
}

std::vector<double> recall_of_most_confident(const ConfidenceCurve& curve, double share) {
  std::vector<double> recall;
  if (curve.kept_share.empty()) return recall;
  const size_t n = curve.kept_share.size();
  const size_t kept = std::clamp<size_t>(static_cast<size_t>(std::ceil(share * n - 1e-9)), 1, n);
  for (const std::vector<double>& line : curve.recall) recall.push_back(line[kept - 1]);
  return recall;
}

nlohmann::json confidence_calibration_json(const ConfidenceCurve& curve) {
  if (curve.kept_share.empty()) return nullptr;
  auto by_threshold = [&](const std::vector<double>& values) {
    nlohmann::json json = nlohmann::json::object();
    for (size_t t = 0; t < curve.thresholds.size(); ++t) json[curve.thresholds[t].key()] = values[t];
    return json;
  };
  nlohmann::json points = nlohmann::json::array();
  for (size_t k = 0; k < curve.kept_share.size(); ++k) {
    std::vector<double> at_k;
    for (const std::vector<double>& line : curve.recall) at_k.push_back(line[k]);
    points.push_back(
        {{"kept_share", curve.kept_share[k]}, {"min_confidence", curve.min_confidence[k]}, {"recall", by_threshold(at_k)}});
  }
  nlohmann::json keys = nlohmann::json::array();
  for (const RecallThreshold& threshold : curve.thresholds) keys.push_back(threshold.key());
  return {{"thresholds", keys},
          {"recall_of_most_confident_80", by_threshold(recall_of_most_confident(curve, 0.8))},
          {"recall_all", by_threshold(recall_of_most_confident(curve, 1.0))},
          {"curve", points}};
}

std::string confidence_curve_svg(const ConfidenceCurve& curve) {
  constexpr double kWidth = 420, kHeight = 260, kLeft = 50, kRight = 110, kTop = 15, kBottom = 45;
  constexpr const char* kColours[] = {"#1565c0", "#2e7d32", "#ef6c00", "#6a1b9a", "#c62828"};
  const double plot_w = kWidth - kLeft - kRight, plot_h = kHeight - kTop - kBottom;
  auto x_of = [&](double share) { return kLeft + plot_w * share; };
  auto y_of = [&](double recall) { return kTop + plot_h * (1.0 - recall); };
  std::string svg = svg_chart_start(kWidth, kHeight, kLeft, kTop, plot_w, plot_h);
  for (int tick = 0; tick <= 4; ++tick) {
    const double y = y_of(tick / 4.0), x = x_of(tick / 4.0);
    svg += fmt::format(R"(<line x1="{0}" y1="{1}" x2="{2}" y2="{1}" stroke="#ddd"/>)", kLeft, y, kLeft + plot_w);
    svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="end">{:.2f}</text>)", kLeft - 5, y + 4, tick / 4.0);
    svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="middle">{:.2f}</text>)", x, kTop + plot_h + 16, tick / 4.0);
  }
  svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="middle">share of queries kept, most confident first</text>)",
                     kLeft + plot_w / 2, kHeight - 8);
  for (size_t t = 0; t < curve.recall.size(); ++t) {
    const char* colour = kColours[t % std::size(kColours)];
    std::string points = fmt::format("{:.1f},{:.1f}", x_of(0), y_of(curve.recall[t].empty() ? 0 : curve.recall[t][0]));
    for (size_t k = 0; k < curve.recall[t].size(); ++k) {
      points += fmt::format(" {:.1f},{:.1f}", x_of(curve.kept_share[k]), y_of(curve.recall[t][k]));
    }
    svg += fmt::format(R"(<polyline points="{}" fill="none" stroke="{}" stroke-width="2"/>)", points, colour);
    svg += fmt::format(R"(<text x="{}" y="{}" fill="{}">recall {:g} m, {:g}&#176;</text>)", kLeft + plot_w + 8,
                       kTop + 14 + 16.0 * t, colour, curve.thresholds[t].position_m, curve.thresholds[t].orientation_deg);
  }
  svg += "</svg>";
  return svg;
}

}  // namespace obscura
