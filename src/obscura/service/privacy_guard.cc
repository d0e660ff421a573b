#include "obscura/service/privacy_guard.h"

#include <vector>

#include "obscura/io/image_codec.h"
#include "obscura/service/service_error.h"

namespace obscura {
namespace {

// Edge and border maps are lines: even thick borders on a fine segmentation leave most
// of the image white. A two-valued image that is mostly black is a thresholded photo.
constexpr double kMaxBlackFraction = 0.4;
// In a segment map only pixel pairs across a segment border differ; in a photograph
// sensor noise makes most neighbours differ, even in flat regions.
constexpr double kMinEqualNeighbourFraction = 0.8;

long count_distinct_values(const cv::Mat& image) {
  std::vector<bool> seen(image.channels() == 1 ? 256 : (1 << 24), false);
  long count = 0;
  for (int y = 0; y < image.rows; ++y) {
    const uint8_t* row = image.ptr<uint8_t>(y);
    for (int x = 0; x < image.cols; ++x) {
      const uint8_t* p = row + x * image.channels();
      const size_t key = image.channels() == 1 ? p[0] : (size_t{p[0]} << 16) | (size_t{p[1]} << 8) | p[2];
      if (!seen[key]) {
        seen[key] = true;
        ++count;
      }
    }
  }
  return count;
}

[[noreturn]] void refuse(std::string_view scheme_name, QueryForm form, const std::string& what) {
  throw ServiceError(ServiceErrorType::kNotInScheme,
                     fmt::format("the query is not in the map's scheme {} (whose images are {}): {}. Obfuscate the "
                                 "photo on the client (obscura client localize does) and send only the result; the "
                                 "server never accepts original photos",
                                 scheme_name, query_form_name(form), what));
}

}  // namespace

QueryForm query_form(const ObfuscationScheme& resolved_scheme) {
  const std::string& method = resolved_scheme.method;
  if (method == "canny" || method == "edges-ldc") return QueryForm::kTwoValued;
  if (method == "segment" || method == "labels") {
    return resolved_scheme.params.get_string("render", "") == "borders" ? QueryForm::kTwoValued
                                                                        : QueryForm::kPiecewiseConstant;
  }
  return QueryForm::kUnconstrained;
}

std::string_view query_form_name(QueryForm form) {
  switch (form) {
    case QueryForm::kTwoValued: return "two-valued";
    case QueryForm::kPiecewiseConstant: return "piecewise-constant";
    case QueryForm::kUnconstrained: return "unconstrained";
  }
  return "";
}

QueryImageStatistics query_image_statistics(const cv::Mat& image) {
  QueryImageStatistics stats;
  stats.channels = image.channels();
  if (image.empty() || image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) return stats;
  stats.distinct_values = count_distinct_values(image);
  long black = 0, equal = 0;
  const size_t pixel_bytes = image.elemSize();
  for (int y = 0; y < image.rows; ++y) {
    const uint8_t* row = image.ptr<uint8_t>(y);
    for (int x = 0; x < image.cols; ++x) {
      const uint8_t* p = row + x * pixel_bytes;
      bool zero = true;
      for (size_t c = 0; c < pixel_bytes; ++c) zero = zero && p[c] == 0;
      black += zero;
      if (x + 1 < image.cols) equal += std::equal(p, p + pixel_bytes, p + pixel_bytes);
    }
  }
  stats.black_fraction = static_cast<double>(black) / static_cast<double>(image.total());
  const double pairs = static_cast<double>(image.rows) * std::max(image.cols - 1, 0);
  stats.equal_neighbour_fraction = pairs > 0 ? equal / pairs : 1.0;
  return stats;
}

void check_query_encoding_in_scheme(std::string_view encoded, QueryForm form, std::string_view scheme_name) {
  if (form != QueryForm::kUnconstrained && has_jpeg_signature(encoded)) {
    refuse(scheme_name, form, "it is a JPEG, and JPEG is lossy: the map's queries are sent lossless (PNG or PBM+zstd)");
  }
}

void check_query_in_scheme(const cv::Mat& image, QueryForm form, std::string_view scheme_name) {
  if (form == QueryForm::kUnconstrained) return;
  if (form == QueryForm::kTwoValued) {
    if (!is_two_valued(image)) {
      const QueryImageStatistics stats = query_image_statistics(image);
      refuse(scheme_name, form,
             fmt::format("it has {} channel(s) and {} distinct values, expected one channel of 0 and 255 (sent "
                         "lossless, as bilevel PNG or PBM+zstd)",
                         stats.channels, stats.distinct_values));
    }
    const QueryImageStatistics stats = query_image_statistics(image);
    if (stats.black_fraction > kMaxBlackFraction) {
      refuse(scheme_name, form,
             fmt::format("{:.0f}% of it is black, expected thin black lines on white (at most {:.0f}%): it looks "
                         "like a thresholded photograph",
                         100 * stats.black_fraction, 100 * kMaxBlackFraction));
    }
    return;
  }
  if (image.channels() != 3) {
    refuse(scheme_name, form, fmt::format("it has {} channel(s), expected a colour segment map", image.channels()));
  }
  const QueryImageStatistics stats = query_image_statistics(image);
  if (stats.equal_neighbour_fraction < kMinEqualNeighbourFraction) {
    refuse(scheme_name, form,
           fmt::format("only {:.0f}% of neighbouring pixels are identical and it has {} distinct colours, expected "
                       "regions of one colour (at least {:.0f}% identical neighbours, sent as PNG): it looks like a "
                       "photograph",
                       100 * stats.equal_neighbour_fraction, stats.distinct_values,
                       100 * kMinEqualNeighbourFraction));
  }
}

}  // namespace obscura
