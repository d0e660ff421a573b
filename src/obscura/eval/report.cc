#include "obscura/eval/report.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "obscura/util/base64.h"

namespace obscura {
namespace {

std::string format_error(double value, const char* unit) {
  return std::isfinite(value) ? fmt::format("{:.3f} {}", value, unit) : std::string("&infin;");
}

constexpr const char* kStyle = R"css(
body { font-family: system-ui, sans-serif; margin: 2em; color: #222; max-width: 1200px; }
table { border-collapse: collapse; margin: 1em 0; }
th, td { border: 1px solid #ccc; padding: 4px 10px; text-align: right; }
th { background: #f0f0f0; }
td:first-child, th:first-child { text-align: left; }
.fail { color: #b00; }
figure { display: inline-block; margin: 0.5em; }
figure img { max-width: 100%; border: 1px solid #ccc; }
pre { background: #f6f6f6; padding: 1em; overflow-x: auto; }
svg text { font-size: 12px; }
)css";

}  // namespace

std::string html_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string svg_chart_start(double width, double height, double left, double top, double plot_width,
                            double plot_height) {
  return fmt::format(R"(<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" viewBox="0 0 {} {}">)",
                     width, height, width, height) +
         fmt::format(R"(<rect x="{}" y="{}" width="{}" height="{}" fill="none" stroke="#888"/>)", left, top,
                     plot_width, plot_height);
}

std::string cumulative_curve_svg(const std::vector<double>& errors, double x_min, double x_max,
                                 const std::string& x_label) {
  constexpr double kWidth = 420, kHeight = 260, kLeft = 50, kRight = 15, kTop = 15, kBottom = 45;
  const double plot_w = kWidth - kLeft - kRight, plot_h = kHeight - kTop - kBottom;
  const double log_min = std::log10(x_min), log_max = std::log10(x_max);
  auto x_of = [&](double value) {
    const double clamped = std::clamp(std::log10(std::max(value, x_min)), log_min, log_max);
    return kLeft + plot_w * (clamped - log_min) / (log_max - log_min);
  };
  auto y_of = [&](double fraction) { return kTop + plot_h * (1.0 - fraction); };

  std::string svg = svg_chart_start(kWidth, kHeight, kLeft, kTop, plot_w, plot_h);
  for (int decade = static_cast<int>(std::ceil(log_min)); decade <= static_cast<int>(std::floor(log_max)); ++decade) {
    const double x = x_of(std::pow(10.0, decade));
    svg += fmt::format(R"(<line x1="{0}" y1="{1}" x2="{0}" y2="{2}" stroke="#ddd"/>)", x, kTop, kTop + plot_h);
    svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="middle">{}</text>)", x, kTop + plot_h + 16,
                       fmt::format("{:g}", std::pow(10.0, decade)));
  }
  for (int tick = 0; tick <= 4; ++tick) {
    const double y = y_of(tick / 4.0);
    svg += fmt::format(R"(<line x1="{0}" y1="{1}" x2="{2}" y2="{1}" stroke="#ddd"/>)", kLeft, y, kLeft + plot_w);
    svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="end">{:.2f}</text>)", kLeft - 5, y + 4, tick / 4.0);
  }
  svg += fmt::format(R"(<text x="{}" y="{}" text-anchor="middle">{}</text>)", kLeft + plot_w / 2, kHeight - 8,
                     html_escape(x_label));

  std::vector<double> sorted;
  for (double e : errors) {
    if (std::isfinite(e)) sorted.push_back(e);
  }
  std::sort(sorted.begin(), sorted.end());
  if (!errors.empty()) {
    std::string points = fmt::format("{:.1f},{:.1f}", x_of(x_min), y_of(0));
    for (size_t i = 0; i < sorted.size(); ++i) {
      const double x = x_of(sorted[i]);
      points += fmt::format(" {:.1f},{:.1f} {:.1f},{:.1f}", x, y_of(static_cast<double>(i) / errors.size()), x,
                            y_of(static_cast<double>(i + 1) / errors.size()));
    }
    points += fmt::format(" {:.1f},{:.1f}", x_of(x_max), y_of(static_cast<double>(sorted.size()) / errors.size()));
    svg += fmt::format(R"(<polyline points="{}" fill="none" stroke="#1565c0" stroke-width="2"/>)", points);
  }
  svg += "</svg>";
  return svg;
}

std::string render_report_html(const ReportInput& input) {
  const AccuracySummary& summary = input.summary;
  std::string html = "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" +
                     html_escape(input.title) + "</title><style>" + kStyle + "</style></head><body>\n";
  html += "<h1>" + html_escape(input.title) + "</h1>\n";

  html += "<h2>Accuracy</h2>\n<table><tr><th>queries</th><th>localized</th>";
  for (const RecallThreshold& threshold : summary.thresholds) {
    html += fmt::format("<th>recall ({} m, {}&deg;)</th>", threshold.position_m, threshold.orientation_deg);
  }
  html += "<th>median position</th><th>median orientation</th><th>mean time</th></tr>\n";
  html += fmt::format("<tr><td>{}</td><td>{}</td>", summary.queries, summary.localized);
  for (double recall : summary.recall) html += fmt::format("<td>{:.3f}</td>", recall);
  html += fmt::format("<td>{}</td><td>{}</td><td>{:.0f} ms</td></tr></table>\n",
                      format_error(summary.median_position_error_m, "m"),
                      format_error(summary.median_orientation_error_deg, "&deg;"), summary.mean_time_ms);

  std::vector<double> positions, orientations;
  for (const QueryOutcome& outcome : input.outcomes) {
    positions.push_back(outcome.position_error_m);
    orientations.push_back(outcome.orientation_error_deg);
  }
  html += "<h2>Cumulative error</h2>\n<div>";
  html += cumulative_curve_svg(positions, 1e-3, 10.0, "position error (m)");
  html += cumulative_curve_svg(orientations, 1e-2, 100.0, "orientation error (deg)");
  html += "</div>\n";

  for (const ReportTable& table : input.tables) {
    html += "<h2>" + html_escape(table.title) + "</h2>\n<table><tr>";
    for (const std::string& cell : table.header) html += "<th>" + html_escape(cell) + "</th>";
    html += "</tr>\n";
    for (const auto& row : table.rows) {
      html += "<tr>";
      for (const std::string& cell : row) html += "<td>" + html_escape(cell) + "</td>";
      html += "</tr>\n";
    }
    html += "</table>\n";
  }

  for (const ReportChart& chart : input.charts) {
    html += "<h2>" + html_escape(chart.title) + "</h2>\n<div>" + chart.svg + "</div>\n<p>" + html_escape(chart.caption) +
            "</p>\n";
  }

  if (!input.figures.empty()) {
    html += "<h2>Examples</h2>\n";
    for (const ReportFigure& figure : input.figures) {
      html += "<figure><img alt=\"" + html_escape(figure.caption) + "\" src=\"data:image/jpeg;base64," +
              base64_encode(figure.jpeg) + "\"><figcaption>" + html_escape(figure.caption) + "</figcaption></figure>\n";
    }
  }

  html += "<h2>Queries</h2>\n<table><tr><th>query</th><th>position error</th><th>orientation error</th>"
          "<th>time</th><th>note</th></tr>\n";
  for (size_t i = 0; i < input.outcomes.size(); ++i) {
    const QueryOutcome& outcome = input.outcomes[i];
    const std::string reason = i < input.reasons.size() ? input.reasons[i] : "";
    html += fmt::format("<tr{}><td>{}</td><td>{}</td><td>{}</td><td>{:.0f} ms</td><td>{}</td></tr>\n",
                        outcome.localized ? "" : " class=\"fail\"", html_escape(outcome.name),
                        format_error(outcome.position_error_m, "m"),
                        format_error(outcome.orientation_error_deg, "&deg;"), outcome.time_ms,
                        html_escape(outcome.localized ? "" : reason));
  }
  html += "</table>\n<h2>Configuration</h2>\n<pre>" + html_escape(input.config.dump(2)) + "</pre>\n</body></html>\n";
  return html;
}

}  // namespace obscura
