#include "scheme_options.h"

#include "obscura/util/error.h"
#include "obscura/util/params.h"

namespace obscura::cli {

ObfuscationScheme scheme_from_options(const std::string& name, const std::vector<std::string>& settings,
                                      const char* option_name) {
  ObfuscationScheme scheme = ObfuscationScheme::parse(name);
  const Params extra = Params::parse(settings, option_name);
  for (const auto& [key, value] : extra.values()) scheme.params.set(key, value);
  return scheme;
}

FeatureConfig feature_config_from_options(const std::string& name, const std::vector<std::string>& settings) {
  FeatureConfig config;
  config.extractor = name;
  config.params = Params::parse(settings, "--feature-set");
  return config;
}

RetrievalConfig retrieval_config_from_options(const std::string& method, const std::string& source,
                                              const std::string& extractor, const std::vector<std::string>& settings) {
  RetrievalConfig config;
  config.method = parse_retrieval_method(method, "--retrieval");
  config.source = parse_retrieval_source(source, "--retrieval-source");
  config.extractor = extractor;
  config.params = Params::parse(settings, "--retrieval-set");
  return config;
}

}  // namespace obscura::cli
