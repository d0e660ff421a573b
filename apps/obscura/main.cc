#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "commands.h"
#include "malloc_tuning.h"
#include "obscura/util/error.h"

int main(int argc, char** argv) {
  using namespace obscura::cli;
  reexec_with_huge_page_malloc(argc, argv);
  keep_freed_memory_for_reuse();
  CLI::App app{
      "obscura: privacy-preserving structureless visual localization on obfuscated images.\n"
      "Exit codes: 0 success, 1 failure (one-line reason on stderr), 2 bad command line;\n"
      "subcommands with more outcomes list them in their --help."};
  app.name("obscura");
  app.set_version_flag("--version", std::string("obscura ") + OBSCURA_VERSION);
  app.require_subcommand(1);
  GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "No progress display")->configurable(false);
  app.add_option("--models-dir", global.models_dir,
                 "Folder of the ONNX models (default: $OBSCURA_MODELS, ../shared/models, ./models)");
  app.fallthrough();
  add_obfuscate_command(app, global);
  add_match_command(app, global);

  add_map_command(app, global);
  add_localize_command(app, global);
  add_eval_command(app, global);
  add_privacy_command(app, global);
  add_serve_command(app, global);
  add_client_command(app, global);

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const ExitWith& e) {
    return e.code;
  } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "obscura: %s (see obscura --help)\n", e.what());
    return 2;
  } catch (const obscura::Error& e) {
    std::fprintf(stderr, "obscura: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "obscura: internal error: %s\n", e.what());
    return 1;
  }
  return 0;
}
