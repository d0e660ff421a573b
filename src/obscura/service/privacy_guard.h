#pragma once

#include <string>
#include <string_view>

#include <opencv2/core.hpp>

#include "obscura/obfuscation/scheme.h"

namespace obscura {

// What every image obfuscated with a scheme looks like, as far as a server can check
// without the original:
//  - two-valued: edge and border maps (canny, edges-ldc, render=borders): one channel,
//    every pixel 0 or 255, thin black lines on a mostly white image;
//  - piecewise-constant: colour segment maps (render=masks / random / semantic): large
//    regions of exactly one colour, sent lossless;
//  - unconstrained: original, blur, pixelize, anonymize. These hide no structure a
//    server could test for, so only the decoding limits apply.
enum class QueryForm { kTwoValued, kPiecewiseConstant, kUnconstrained };
QueryForm query_form(const ObfuscationScheme& resolved_scheme);
std::string_view query_form_name(QueryForm form);  // "two-valued" | "piecewise-constant" | "unconstrained"

// The same from the encoded bytes alone, before anything is decoded: a JPEG cannot hold
// a two-valued or piecewise-constant image exactly, so decoding one (which a hostile
// file can make costly) would be wasted work.
void check_query_encoding_in_scheme(std::string_view encoded, QueryForm form, std::string_view scheme_name);

// Throws ServiceError(kNotInScheme) with the reason when `image` (as decoded) cannot be
// an output of a scheme of `form`, e.g. a photograph sent to a borders map. The server
// calls this before extracting anything, so a refused image is never processed further.
void check_query_in_scheme(const cv::Mat& image, QueryForm form, std::string_view scheme_name);

// Statistics the check uses, exposed for tests and reasons.
struct QueryImageStatistics {
  int channels = 0;
  long distinct_values = 0;           // grey levels or BGR colours
  double black_fraction = 0;          // pixels equal to 0 (two-valued images)
  double equal_neighbour_fraction = 0;  // horizontally adjacent pixel pairs that are identical
};
QueryImageStatistics query_image_statistics(const cv::Mat& image);

}  // namespace obscura
