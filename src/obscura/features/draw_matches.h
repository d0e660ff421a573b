#pragma once

#include <utility>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "obscura/features/features.h"

namespace obscura {

enum class MatchVerdict { kUnknown, kCorrect, kWrong };

// The two images side by side (grey backgrounds keep colours readable), each match a
// line between its keypoints: green when correct, red when wrong, yellow when unknown.
// `verdicts` is empty (all unknown) or one per match. The canvas is scaled down to at
// most `max_width` pixels wide.
cv::Mat draw_matches(const cv::Mat& image_a, const Features& features_a, const cv::Mat& image_b,
                     const Features& features_b, const std::vector<Match>& matches,
                     const std::vector<MatchVerdict>& verdicts, int max_width = 2400);

// The same drawing for matched pixel positions (COLMAP convention), e.g. a pose's
// inlier matches.
cv::Mat draw_matched_points(const cv::Mat& image_a, const cv::Mat& image_b,
                            const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>>& matches,
                            const std::vector<MatchVerdict>& verdicts, int max_width = 2400);

}  // namespace obscura
