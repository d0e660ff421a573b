#pragma once

#include <filesystem>

namespace obscura::testing {

// The obscura binary the CLI tests run; only obscura_cli_test is built with its path.
inline std::filesystem::path cli_path() { return OBSCURA_CLI_PATH; }

}  // namespace obscura::testing
