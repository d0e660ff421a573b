#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "obscura/eval/accuracy.h"

namespace obscura {

// An image shown in the report (the obfuscated query beside its references, say).
struct ReportFigure {
  std::string caption;
  std::string jpeg;  // encoded JPEG bytes, inlined as base64
};

// A table of extra numbers (bandwidth, timings): a header row and data rows.
struct ReportTable {
  std::string title;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

// A chart (inline SVG) with a caption.
struct ReportChart {
  std::string title;
  std::string svg;
  std::string caption;
};

struct ReportInput {
  std::string title;
  nlohmann::json config;
  AccuracySummary summary;
  std::vector<QueryOutcome> outcomes;
  std::vector<std::string> reasons;  // per outcome: why it was not localized ("" if it was)
  std::vector<ReportTable> tables;
  std::vector<ReportChart> charts;
  std::vector<ReportFigure> figures;
};

// A self-contained HTML page (no external resources): the accuracy table, cumulative
// error curves as inline SVG, the per-query table, extra tables and figures.
std::string render_report_html(const ReportInput& input);

// An SVG plot of the fraction of queries with error <= x, x on a log axis from `x_min` to
// `x_max`. Infinite errors (failures) never reach the curve.
std::string cumulative_curve_svg(const std::vector<double>& errors, double x_min, double x_max,
                                 const std::string& x_label);

std::string html_escape(const std::string& text);

// The opening <svg> tag of a width x height chart and the frame of its plot area (left,
// top, plot_width x plot_height), as every chart of the reports starts.
std::string svg_chart_start(double width, double height, double left, double top, double plot_width,
                            double plot_height);

}  // namespace obscura
