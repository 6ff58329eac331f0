// ijpf: self-identification and control of a Yale Model O hand (see ../shared/design.md).
// Exit codes: 0 success, 2 bad input or usage (one line on stderr), 1 anything else.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <iostream>

#include "commands.h"

int main(int argc, char** argv) {
  CLI::App app{"ijpf: inverse-Jacobian particle filter for in-hand manipulation"};
  app.require_subcommand(1);
  ijpf::cli::Run run;
  ijpf::cli::add_bench(app, &run);
  ijpf::cli::add_prior(app, &run);
  ijpf::cli::add_run(app, &run);
  ijpf::cli::add_servo(app, &run);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "ijpf: " << e.what() << " (see ijpf --help)\n";
    return 2;
  }
  try {
    return run ? run() : 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "ijpf: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ijpf: " << e.what() << "\n";
    return 1;
  }
}
