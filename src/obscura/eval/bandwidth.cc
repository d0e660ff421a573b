#include "obscura/eval/bandwidth.h"

#include <fmt/format.h>

#include "obscura/io/image_codec.h"

namespace obscura {
namespace {

constexpr int kFeaturesCompared = 1000;
// Descriptor lengths: SIFT's 4x4x8 histogram; XFeat's descriptor head outputs 64 values.
constexpr int kSiftDimension = 128;
constexpr int kXfeatDimension = 64;
constexpr int kHalfBytes = 2;

const char* const kEncodings[] = {"jpg_q80", "png", "bilevel_png", "pbm_zst"};

std::string kilobytes(double bytes) { return fmt::format("{:.1f} kB", bytes / 1000.0); }

}  // namespace

nlohmann::json query_encoding_bytes(const cv::Mat& obfuscated) {
  EncodeOptions jpeg;
  jpeg.jpeg_quality = 80;
  nlohmann::json bytes = {{"jpg_q80", encode_image(obfuscated, ImageFormat::jpg, jpeg).size()},
                          {"png", encode_image(obfuscated, ImageFormat::png).size()},
                          {"bilevel_png", nullptr},
                          {"pbm_zst", nullptr}};
  if (is_two_valued(obfuscated)) {
    bytes["bilevel_png"] = encode_image(obfuscated, ImageFormat::bilevel_png).size();
    bytes["pbm_zst"] = encode_image(obfuscated, ImageFormat::pbm_zst).size();
  }
  return bytes;
}

nlohmann::json feature_bytes(int count) {
  nlohmann::json json = nlohmann::json::object();
  for (const auto& [name, dimension] : {std::pair{"sift", kSiftDimension}, {"xfeat", kXfeatDimension}}) {
    const int per_feature = dimension * kHalfBytes + 2 * kHalfBytes;
    json[name] = {{"dimension", dimension}, {"bytes_per_feature", per_feature}, {"bytes", per_feature * count}};
  }
  return json;
}

nlohmann::json bandwidth_summary(const std::vector<nlohmann::json>& query_details,
                                 const nlohmann::json& map_bytes_per_reference) {
  nlohmann::json per_query = nlohmann::json::object();
  int with_sizes = 0;
  for (const char* encoding : kEncodings) {
    double sum = 0;
    int count = 0;
    for (const nlohmann::json& details : query_details) {
      if (!details.is_object() || !details.contains("query_bytes")) continue;
      const nlohmann::json& value = details["query_bytes"].value(encoding, nlohmann::json());
      if (!value.is_number()) continue;
      sum += value.get<double>();
      ++count;
    }
    with_sizes = std::max(with_sizes, count);
    per_query[encoding] = count ? nlohmann::json(sum / count) : nlohmann::json();
  }
  if (with_sizes == 0) return nullptr;
  return {{"queries", with_sizes},
          {"mean_query_bytes", per_query},
          {"map_bytes_per_reference", map_bytes_per_reference},
          {"features_1000", feature_bytes(kFeaturesCompared)}};
}

std::optional<ReportTable> bandwidth_table(const nlohmann::json& summary) {
  if (!summary.is_object()) return std::nullopt;
  ReportTable table;
  table.title = "Bandwidth";
  table.header = {"what", "bytes"};
  const nlohmann::json& means = summary["mean_query_bytes"];
  const std::pair<const char*, const char*> labels[] = {{"jpg_q80", "query, JPEG q80 (mean)"},
                                                        {"png", "query, PNG (mean)"},
                                                        {"bilevel_png", "query, bilevel PNG (mean)"},
                                                        {"pbm_zst", "query, PBM + zstd (mean)"}};
  for (const auto& [key, label] : labels) {
    if (means.contains(key) && means[key].is_number()) table.rows.push_back({label, kilobytes(means[key].get<double>())});
  }
  const nlohmann::json& map = summary.value("map_bytes_per_reference", nlohmann::json());
  if (map.is_object()) {
    for (const auto& [key, value] : map.items()) {
      if (value.is_number()) table.rows.push_back({"map per reference: " + key, kilobytes(value.get<double>())});
    }
  }
  for (const auto& [name, cost] : summary["features_1000"].items()) {
    table.rows.push_back({fmt::format("1000 {} features ({}-D, half precision)", name, cost["dimension"].get<int>()),
                          kilobytes(cost["bytes"].get<double>())});
  }
  return table;
}

}  // namespace obscura
