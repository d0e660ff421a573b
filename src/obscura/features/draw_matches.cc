#include "obscura/features/draw_matches.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "obscura/util/error.h"

namespace obscura {
namespace {

cv::Mat as_bgr(const cv::Mat& image) {
  cv::Mat gray, bgr;
  if (image.channels() == 1) gray = image;
  else cv::cvtColor(image, gray, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  cv::cvtColor(gray, bgr, cv::COLOR_GRAY2BGR);
  return bgr;
}

}  // namespace

cv::Mat draw_matches(const cv::Mat& image_a, const Features& features_a, const cv::Mat& image_b,
                     const Features& features_b, const std::vector<Match>& matches,
                     const std::vector<MatchVerdict>& verdicts, int max_width) {
  check_matches(matches, features_a.size(), features_b.size(), "draw_matches");
  return draw_matched_points(image_a, image_b, matched_pixels(features_a, features_b, matches), verdicts, max_width);
}

cv::Mat draw_matched_points(const cv::Mat& image_a, const cv::Mat& image_b,
                            const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& matches,
                            const std::vector<MatchVerdict>& verdicts, int max_width) {
  if (image_a.empty() || image_b.empty()) fail("draw_matches: an image is empty");
  if (image_a.depth() != CV_8U || image_b.depth() != CV_8U) fail("draw_matches: expected 8-bit images");
  if (!verdicts.empty() && verdicts.size() != matches.size()) {
    fail("draw_matches: {} verdicts for {} matches", verdicts.size(), matches.size());
  }
  const double scale = std::min(1.0, static_cast<double>(max_width) / (image_a.cols + image_b.cols));
  cv::Mat a, b;
  cv::resize(as_bgr(image_a), a, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::resize(as_bgr(image_b), b, cv::Size(), scale, scale, cv::INTER_AREA);
  cv::Mat canvas(std::max(a.rows, b.rows), a.cols + b.cols, CV_8UC3, cv::Scalar(0, 0, 0));
  a.copyTo(canvas(cv::Rect(0, 0, a.cols, a.rows)));
  b.copyTo(canvas(cv::Rect(a.cols, 0, b.cols, b.rows)));
  // Dim the photos so the lines stand out.
  canvas *= 0.6;

  // COLMAP coordinates (pixel corner origin) to canvas pixel centres; sub-pixel drawing
  // with 4 fractional bits.
  constexpr int kShift = 4;
  const auto point = [&](const Eigen::Vector2d& pixel, int x_offset) {
    return cv::Point(static_cast<int>((pixel.x() * scale - 0.5 + x_offset) * (1 << kShift)),
                     static_cast<int>((pixel.y() * scale - 0.5) * (1 << kShift)));
  };
  // Wrong matches first, so correct ones are drawn on top.
  for (int pass = 0; pass < 2; ++pass) {
    for (size_t i = 0; i < matches.size(); ++i) {
      const MatchVerdict verdict = verdicts.empty() ? MatchVerdict::kUnknown : verdicts[i];
      if ((pass == 0) != (verdict == MatchVerdict::kWrong)) continue;
      const cv::Scalar colour = verdict == MatchVerdict::kCorrect ? cv::Scalar(60, 220, 60)
                                : verdict == MatchVerdict::kWrong ? cv::Scalar(50, 50, 230)
                                                                  : cv::Scalar(40, 220, 230);
      const cv::Point pa = point(matches[i].first, 0);
      const cv::Point pb = point(matches[i].second, a.cols);
      cv::line(canvas, pa, pb, colour, 1, cv::LINE_AA, kShift);
      cv::circle(canvas, pa, 2 << kShift, colour, 1, cv::LINE_AA, kShift);
      cv::circle(canvas, pb, 2 << kShift, colour, 1, cv::LINE_AA, kShift);
    }
  }
  return canvas;
}

}  // namespace obscura
