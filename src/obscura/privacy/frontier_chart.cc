#include "obscura/privacy/frontier_chart.h"

#include <fmt/format.h>

#include "obscura/eval/report.h"
#include "obscura/util/atomic_file.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

namespace fs = std::filesystem;

nlohmann::json parse_json_file(const fs::path& file) {
  try {
    return nlohmann::json::parse(read_file(file));
  } catch (const nlohmann::json::exception& e) {
    fail("{}: not valid JSON: {}", file.string(), e.what());
  }
}

double recall_value(const nlohmann::json& recall, const std::string& key, const std::string& where) {
  if (!recall.is_object() || !recall.contains(key) || !recall[key].is_number()) {
    fail("{}: expected a number at recall.\"{}\"", where, key);
  }
  const double value = recall[key].get<double>();
  if (!(value >= 0 && value <= 1)) fail("{}: recall.\"{}\" = {} must be in [0, 1]", where, key, value);
  return value;
}

double category_fraction(const nlohmann::json& objects) {
  int found = 0, recalled = 0;
  for (const auto& [category, counts] : objects.items()) {
    found += counts.value("original", 0);
    recalled += counts.value("recalled", 0);
  }
  return found ? static_cast<double>(recalled) / found : 0.0;
}

}  // namespace

std::map<std::string, SchemeRecall> read_scheme_recall(const fs::path& file) {
  const nlohmann::json input = parse_json_file(file);
  if (!input.is_object() || !input.contains("schemes") || !input["schemes"].is_object()) {
    fail("{}: expected an object with \"schemes\": {{NAME: {{\"metrics\": PATH}} or {{\"recall\": {{...}}}}}}",
         file.string());
  }
  std::map<std::string, SchemeRecall> result;
  for (const auto& [name, entry] : input["schemes"].items()) {
    const std::string where = fmt::format("{}: schemes.\"{}\"", file.string(), name);
    SchemeRecall recall;
    nlohmann::json values;
    if (entry.is_object() && entry.contains("metrics") && entry["metrics"].is_string()) {
      fs::path metrics = entry["metrics"].get<std::string>();
      if (metrics.is_relative()) metrics = file.parent_path() / metrics;
      if (!fs::is_regular_file(metrics)) fail("{}: metrics file {} not found", where, metrics.string());
      values = parse_json_file(metrics).value("recall", nlohmann::json());
      recall.source = metrics.string();
    } else if (entry.is_object() && entry.contains("recall")) {
      values = entry["recall"];
      recall.source = entry.value("source", file.string());
    } else {
      fail("{}: expected {{\"metrics\": PATH}} or {{\"recall\": {{\"0.25m_2deg\": R, \"0.05m_1deg\": R}}}}", where);
    }
    recall.coarse = recall_value(values, "0.25m_2deg", where);
    recall.fine = recall_value(values, "0.05m_1deg", where);
    result[name] = recall;
  }
  return result;
}

std::vector<FrontierPoint> frontier_points(const nlohmann::json& privacy,
                                           const std::map<std::string, SchemeRecall>& recall) {
  if (!privacy.is_object() || !privacy.contains("methods") || !privacy["methods"].is_array()) {
    fail("privacy report: expected \"methods\" (an array), as privacy-report writes it");
  }
  std::vector<FrontierPoint> points;
  for (const nlohmann::json& method : privacy["methods"]) {
    const std::string name = method.value("name", "");
    const auto found = recall.find(name);
    if (found == recall.end()) continue;
    const nlohmann::json& text = method.contains("text_calibrated") ? method["text_calibrated"] : method.at("text");
    points.push_back({name, text.value("exact_fraction", 0.0), category_fraction(method.value("objects", nlohmann::json::object())),
                      found->second});
  }
  return points;
}

std::string frontier_svg(const std::vector<FrontierPoint>& points) {
  constexpr int kPanel = 330, kTop = 30, kLeft = 50, kGap = 60, kLegend = 330;
  constexpr int kWidth = kLeft + 2 * kPanel + kGap + kLegend, kHeight = kTop + kPanel + 50;
  const char* palette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                           "#7f7f7f", "#bcbd22", "#17becf", "#393b79", "#637939", "#8c6d31", "#843c39",
                           "#7b4173", "#3182bd", "#e6550d", "#31a354", "#756bb1", "#636363"};
  std::string svg = fmt::format(
      "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{0}\" height=\"{1}\" viewBox=\"0 0 {0} {1}\" "
      "font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"{0}\" height=\"{1}\" fill=\"white\"/>\n",
      kWidth, kHeight);
  const char* titles[] = {"words read by the calibrated attacker", "objects found again (persons, vehicles, faces)"};
  for (int panel = 0; panel < 2; ++panel) {
    const int x0 = kLeft + panel * (kPanel + kGap);
    svg += fmt::format("<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#444\"/>\n", x0, kTop,
                       kPanel, kPanel);
    for (int tick = 0; tick <= 4; ++tick) {
      const double at = tick * kPanel / 4.0;
      svg += fmt::format(
          "<line x1=\"{0:.1f}\" y1=\"{1}\" x2=\"{0:.1f}\" y2=\"{2}\" stroke=\"#ddd\"/>"
          "<text x=\"{0:.1f}\" y=\"{3}\" text-anchor=\"middle\">{4}%</text>\n",
          x0 + at, kTop, kTop + kPanel, kTop + kPanel + 14, tick * 25);
      svg += fmt::format(
          "<line x1=\"{0}\" y1=\"{1:.1f}\" x2=\"{2}\" y2=\"{1:.1f}\" stroke=\"#ddd\"/>"
          "<text x=\"{3}\" y=\"{4:.1f}\" text-anchor=\"end\">{5:.2f}</text>\n",
          x0, kTop + kPanel - at, x0 + kPanel, x0 - 4, kTop + kPanel - at + 4, tick / 4.0);
    }
    svg += fmt::format("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>\n", x0 + kPanel / 2, kTop + kPanel + 32,
                       titles[panel]);
    svg += fmt::format(
        "<text x=\"{0}\" y=\"{1}\" text-anchor=\"middle\" transform=\"rotate(-90 {0} {1})\">localization recall</text>\n",
        x0 - 36, kTop + kPanel / 2);
    for (size_t k = 0; k < points.size(); ++k) {
      const FrontierPoint& p = points[k];
      const char* colour = palette[k % (sizeof(palette) / sizeof(palette[0]))];
      const double x = x0 + kPanel * (panel == 0 ? p.words_read : p.objects_found);
      const double y_coarse = kTop + kPanel * (1 - p.recall.coarse), y_fine = kTop + kPanel * (1 - p.recall.fine);
      svg += fmt::format(
          "<g><title>{0}: recall {1:.2f} (25 cm, 2&#176;), {2:.2f} (5 cm, 1&#176;); {3:.0f}% of words, {4:.0f}% of "
          "objects</title><line x1=\"{5:.1f}\" y1=\"{6:.1f}\" x2=\"{5:.1f}\" y2=\"{7:.1f}\" stroke=\"{8}\"/>"
          "<circle cx=\"{5:.1f}\" cy=\"{6:.1f}\" r=\"5\" fill=\"{8}\"/>"
          "<circle cx=\"{5:.1f}\" cy=\"{7:.1f}\" r=\"4\" fill=\"white\" stroke=\"{8}\" stroke-width=\"1.5\"/>"
          "<text x=\"{9:.1f}\" y=\"{10:.1f}\" fill=\"{8}\">{11}</text></g>\n",
          html_escape(p.scheme), p.recall.coarse, p.recall.fine, 100 * p.words_read, 100 * p.objects_found, x,
          y_coarse, y_fine, colour, x + 6 + 7 * static_cast<double>(k % 3), y_coarse - 4, k + 1);
    }
  }
  const int legend_x = kLeft + 2 * kPanel + kGap + 10;
  svg += fmt::format(
      "<circle cx=\"{0}\" cy=\"{1}\" r=\"5\" fill=\"#444\"/><text x=\"{2}\" y=\"{3}\">(25 cm, 2&#176;)</text>"
      "<circle cx=\"{4}\" cy=\"{1}\" r=\"4\" fill=\"white\" stroke=\"#444\"/><text x=\"{5}\" y=\"{3}\">(5 cm, 1&#176;)</text>\n",
      legend_x + 5, kTop + 4, legend_x + 14, kTop + 8, legend_x + 120, legend_x + 129);
  for (size_t k = 0; k < points.size(); ++k) {
    svg += fmt::format("<text x=\"{}\" y=\"{}\" fill=\"{}\">{}. {}</text>\n", legend_x, kTop + 28 + 16 * k,
                       palette[k % (sizeof(palette) / sizeof(palette[0]))], k + 1, html_escape(points[k].scheme));
  }
  svg += "</svg>\n";
  return svg;
}

}  // namespace obscura
