#pragma once

#include <vector>

#include <opencv2/core.hpp>

#include "obscura/detection/detection.h"

namespace obscura {

// The text filter of the segment and labels methods. The paper drops SAM's prompt points
// inside text boxes so that letters do not become segments; here every detected text
// region (grown by `grow` px) is given, as a whole, the label most of its pixels already
// have. Inside the region the map is then uniform, so no letter shape survives, and the
// region's outline shows only where it meets other labels (no telltale box).
// `labels` is CV_8U, CV_16U or CV_32S and is modified in place. Returns where the
// filter filled (CV_8UC1, 255 there), or an empty Mat when no text was detected, so that a
// user or a privacy measurement can see what the filter took for text.
cv::Mat fill_text_regions(cv::Mat& labels, const std::vector<Detection>& text, int grow);

// How far text regions are grown: 0.5% of the long image side (8 px at 1600 px), enough
// to cover letter tips outside the detector's quadrilateral.
int text_filter_margin(cv::Size size);

}  // namespace obscura
