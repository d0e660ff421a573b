#include "obscura/map/map_config.h"

#include "obscura/features/extractor.h"
#include "obscura/features/hloc_h5.h"
#include "obscura/features/imported_features.h"
#include "obscura/util/error.h"

namespace obscura {
namespace {

nlohmann::json params_to_json(const Params& params) {
  nlohmann::json json = nlohmann::json::object();
  for (const auto& [key, value] : params.values()) json[key] = value;
  return json;
}

// The object `field` of `json` (absent: no settings).
Params params_from_json(const nlohmann::json& json, const char* field, const char* context) {
  const nlohmann::json settings = json.value(field, nlohmann::json::object());
  if (!settings.is_object()) fail("{}: \"{}\" must be an object of strings", context, field);
  std::map<std::string, std::string> values;
  for (const auto& [key, value] : settings.items()) {
    if (!value.is_string()) fail("{}: \"{}\" parameter '{}' must be a string", context, field, key);
    values[key] = value.get<std::string>();
  }
  return Params(values);
}

std::string string_field(const nlohmann::json& json, const char* key, const char* context) {
  if (!json.is_object() || !json.contains(key) || !json[key].is_string()) {
    fail("{}: expected a string field \"{}\"", context, key);
  }
  return json[key].get<std::string>();
}

}  // namespace

FeatureConfig FeatureConfig::parse(const std::string& features, const Params& params) {
  FeatureConfig config;
  config.params = params;
  if (const auto file = hloc_file_option(features, "--features")) {
    if (!params.values().empty()) fail("--features hloc:FILE: imported features take no extractor settings");
    config.extractor = "hloc";
    config.params.set("file", std::filesystem::absolute(*file).lexically_normal().string());
  } else {
    config.extractor = features;
  }
  return config;
}

std::optional<std::filesystem::path> FeatureConfig::imported_file() const {
  if (extractor != "hloc") return std::nullopt;
  const std::string file = params.get_string("file", "");
  if (file.empty()) fail("map features: imported (hloc) features without a file");
  return std::filesystem::path(file);
}

std::string feature_signature(const FeatureConfig& config, const std::filesystem::path& models_dir) {
  if (const auto file = config.imported_file()) return ImportedFeatures(*file).signature();
  return make_extractor(config.extractor, config.params, models_dir)->signature();
}

nlohmann::json FeatureConfig::to_json() const {
  return {{"extractor", extractor}, {"params", params_to_json(params)}};
}

FeatureConfig FeatureConfig::from_json(const nlohmann::json& json) {
  FeatureConfig config;
  config.extractor = string_field(json, "extractor", "map features");
  config.params = params_from_json(json, "params", "map features");
  return config;
}

RetrievalMethod parse_retrieval_method(const std::string& name, const std::string& field) {
  if (name == "vlad") return RetrievalMethod::kVlad;
  if (name == "none") return RetrievalMethod::kNone;
  fail("{}: expected vlad or none, got '{}'", field, name);
}

std::string retrieval_method_name(RetrievalMethod method) { return method == RetrievalMethod::kVlad ? "vlad" : "none"; }

RetrievalSource parse_retrieval_source(const std::string& name, const std::string& field) {
  if (name == "original") return RetrievalSource::kOriginal;
  if (name == "obfuscated") return RetrievalSource::kObfuscated;
  fail("{}: expected original or obfuscated, got '{}'", field, name);
}

std::string retrieval_source_name(RetrievalSource source) {
  return source == RetrievalSource::kOriginal ? "original" : "obfuscated";
}

Params retrieval_extractor_defaults(const std::string& scheme_method) {
  Params params;
  if (scheme_method != "original") params.set("max_size", "640");
  return params;
}

nlohmann::json RetrievalConfig::to_json() const {
  return {{"method", retrieval_method_name(method)},
          {"source", retrieval_source_name(source)},
          {"extractor", extractor},
          {"extractor_params", params_to_json(extractor_params)},
          {"params", params_to_json(params)}};
}

RetrievalConfig RetrievalConfig::from_json(const nlohmann::json& json) {
  RetrievalConfig config;
  config.method = parse_retrieval_method(string_field(json, "method", "map retrieval"), "map retrieval method");
  config.source = parse_retrieval_source(string_field(json, "source", "map retrieval"), "map retrieval source");
  config.extractor = string_field(json, "extractor", "map retrieval");
  // Maps built before the setting existed used the extractor's defaults.
  config.extractor_params = params_from_json(json, "extractor_params", "map retrieval");
  config.params = params_from_json(json, "params", "map retrieval");
  return config;
}

namespace {

// The retrieval extractor's settings as it reads them. XFeat's need its model to be built,
// so they are compared as written.
std::string extractor_identity(const RetrievalConfig& config) {
  if (config.extractor == "xfeat") return config.extractor + params_to_json(config.extractor_params).dump();
  return make_extractor(config.extractor, config.extractor_params, {})->signature();
}

nlohmann::json without_extractor_params(RetrievalConfig config) {
  config.extractor_params = Params();
  return config.to_json();
}

}  // namespace

bool same_retrieval_settings(const nlohmann::json& stored, const RetrievalConfig& config) {
  const RetrievalConfig old = RetrievalConfig::from_json(stored);
  return without_extractor_params(old) == without_extractor_params(config) &&
         extractor_identity(old) == extractor_identity(config);
}

}  // namespace obscura
