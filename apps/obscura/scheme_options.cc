#include "scheme_options.h"

#include "obscura/features/hloc_h5.h"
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
  return FeatureConfig::parse(name, Params::parse(settings, "--feature-set"));
}

RetrievalConfig retrieval_config_from_options(const ObfuscationScheme& scheme, const std::string& method,
                                              const std::string& source, const std::string& extractor,
                                              const std::vector<std::string>& extractor_settings,
                                              const std::vector<std::string>& settings) {
  RetrievalConfig config;
  // Imported global descriptors shortlist each query's references (QueryImportFiles), so
  // the map itself retrieves nothing.
  config.method =
      hloc_file_option(method, "--retrieval") ? RetrievalMethod::kNone : parse_retrieval_method(method, "--retrieval");
  config.source = parse_retrieval_source(source, "--retrieval-source");
  config.extractor = extractor;
  // Each setting given replaces the scheme's default of its key.
  config.extractor_params = retrieval_extractor_defaults(scheme.method);
  const Params given = Params::parse(extractor_settings, "--retrieval-feature-set");
  for (const auto& [key, value] : given.values()) config.extractor_params.set(key, value);
  config.params = Params::parse(settings, "--retrieval-set");
  return config;
}

}  // namespace obscura::cli

namespace obscura::cli {

void add_import_options(CLI::App* command, ImportArgs* args) {
  command->add_option("--matches", args->matches,
                      "hloc matches.h5 of the queries with their references (LightGlue, ...), used instead of "
                      "matching descriptors; needs --features hloc:FILE and --pairs");
  command->add_option("--pairs", args->pairs,
                      "hloc pairs file (`query reference` per line): each query's references, matched instead of "
                      "the map's retrieval");
}

QueryImportFiles query_imports_from(const std::string& features, const std::string& retrieval, const ImportArgs& args) {
  QueryImportFiles files;
  if (const auto file = hloc_file_option(features, "--features")) files.features = *file;
  if (const auto file = hloc_file_option(retrieval, "--retrieval")) files.global_descriptors = *file;
  files.matches = args.matches;
  files.pairs = args.pairs;
  files.check();
  return files;
}

}  // namespace obscura::cli
