#pragma once

#include <CLI/CLI.hpp>

namespace obscura::cli {

// Options every subcommand sees (set before a subcommand's callback runs).
struct GlobalOptions {
  bool quiet = false;
  std::string models_dir;  // empty: $OBSCURA_MODELS, ../shared/models, ./models
};

// Thrown by a subcommand that ends with an outcome other than success or failure
// (e.g. "not localized"); main() exits with `code`. Such codes are listed in --help.
struct ExitWith {
  int code;
};

// Each subcommand lives in its own cmd_*.cc and registers itself on the root app.
// Its callback throws obscura::Error with a one-line reason on failure; main() turns
// that into exit code 1.
void add_obfuscate_command(CLI::App& app, const GlobalOptions& global);
void add_match_command(CLI::App& app, const GlobalOptions& global);
void add_map_command(CLI::App& app, const GlobalOptions& global);
// `map sfm` and `map align`, under the `map` command.
void add_map_sfm_commands(CLI::App* map, const GlobalOptions& global);
void add_localize_command(CLI::App& app, const GlobalOptions& global);
void add_eval_command(CLI::App& app, const GlobalOptions& global);
void add_privacy_command(CLI::App& app, const GlobalOptions& global);
void add_serve_command(CLI::App& app, const GlobalOptions& global);
void add_client_command(CLI::App& app, const GlobalOptions& global);

}  // namespace obscura::cli
