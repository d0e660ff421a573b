#pragma once

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "obscura/map/map_config.h"
#include "obscura/obfuscation/scheme.h"

namespace obscura::cli {

// `--obfuscation NAME --set key=value ...` (NAME may also be the full
// "segment(granularity=fine,render=borders)" form printed by `map info`).
ObfuscationScheme scheme_from_options(const std::string& name, const std::vector<std::string>& settings,
                                      const char* option_name);

// `--features NAME --feature-set key=value ...`.
FeatureConfig feature_config_from_options(const std::string& name, const std::vector<std::string>& settings);

// `--retrieval vlad|none --retrieval-source original|obfuscated --retrieval-features NAME
//  --retrieval-set key=value ...`.
RetrievalConfig retrieval_config_from_options(const std::string& method, const std::string& source,
                                              const std::string& extractor, const std::vector<std::string>& settings);

}  // namespace obscura::cli
