#pragma once

#include <CLI/CLI.hpp>

#include "obscura/localization/localizer.h"

namespace obscura::cli {

// The pose-estimation options shared by `localize`, `eval` and `serve`
// (--solver, --top-k, --rerank, thresholds, --ransac-seed, --refine).
struct LocalizeArgs {
  std::string solver = "e5p1+lt";
  std::string refine = "none";
  std::string e5p1_scale = "consensus";
  std::string lt_guided_tracks = "auto";
  std::string rerank = "parallax";
  LocalizeOptions options;
};
void add_localize_options(CLI::App* command, LocalizeArgs* args);
LocalizeOptions localize_options_from(const LocalizeArgs& args);

}  // namespace obscura::cli
