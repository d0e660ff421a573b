#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "obscura/localization/query_imports.h"
#include "obscura/map/map_config.h"
#include "obscura/obfuscation/scheme.h"

namespace obscura::cli {

// `--obfuscation NAME --set key=value ...` (NAME may also be the full
// "segment(granularity=fine,render=borders)" form printed by `map info`).
ObfuscationScheme scheme_from_options(const std::string& name, const std::vector<std::string>& settings,
                                      const char* option_name);

// `--features NAME|hloc:FILE --feature-set key=value ...`.
FeatureConfig feature_config_from_options(const std::string& name, const std::vector<std::string>& settings);

// `--retrieval vlad|none|hloc:FILE --retrieval-source original|obfuscated --retrieval-features NAME
//  --retrieval-feature-set key=value ... --retrieval-set key=value ...` for a map of `scheme`
// (whose method chooses the retrieval extractor's defaults).
RetrievalConfig retrieval_config_from_options(const ObfuscationScheme& scheme, const std::string& method,
                                              const std::string& source, const std::string& extractor,
                                              const std::vector<std::string>& extractor_settings,
                                              const std::vector<std::string>& settings);

// `--matches MATCHES.h5 --pairs PAIRS.txt`: hloc's matches for the queries.
struct ImportArgs {
  std::string matches, pairs;
};
void add_import_options(CLI::App* command, ImportArgs* args);
// What --features hloc:FILE, --retrieval hloc:FILE, --matches and --pairs import for the
// queries (empty paths for the stages that run as usual).
QueryImportFiles query_imports_from(const std::string& features, const std::string& retrieval, const ImportArgs& args);

}  // namespace obscura::cli
