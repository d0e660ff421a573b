#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include "obscura/eval/report.h"

namespace obscura {

// What a client would upload for one obfuscated query, per encoding: bytes of JPEG
// (quality 80), PNG, and for two-valued images (borders, edges) bilevel PNG and PBM +
// zstd. {"jpg_q80": n, "png": n, "bilevel_png": n | null, "pbm_zst": n | null}.
nlohmann::json query_encoding_bytes(const cv::Mat& obfuscated);

// The size of `count` local features sent instead of an image, by the convention of the
// paper's bandwidth table: half-precision descriptor values and two half-precision
// keypoint coordinates per feature. {"sift": {"dimension": 128, "bytes_per_feature": ..,
// "bytes": ..}, "xfeat": {...}}.
nlohmann::json feature_bytes(int count);

// The "bandwidth" entry of metrics.json: per encoding, the mean bytes per query over the
// queries whose details hold "query_bytes" (and how many did); the map's bytes per
// reference; the cost of 1000 features. Null when no query has sizes.
nlohmann::json bandwidth_summary(const std::vector<nlohmann::json>& query_details,
                                 const nlohmann::json& map_bytes_per_reference);

// The bandwidth summary as a report table.
std::optional<ReportTable> bandwidth_table(const nlohmann::json& summary);

}  // namespace obscura
