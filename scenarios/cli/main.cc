// ijpf: self-identification and control of a Yale Model O hand (see ../shared/design.md).
// Exit codes: 0 success, 2 bad input or usage (one line on stderr), 1 anything else.
#include <malloc.h>

#include <CLI/CLI.hpp>
#include <cstdlib>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>

#include "commands.h"

int main(int argc, char** argv) {
  // Every control step allocates and frees a camera frame's images (0.3 to 5 MB: the
  // supersampled render, the frame, its grey copy, AprilTag's buffers). glibc serves blocks that
  // size with mmap, or trims the heap's free top back to the kernel, so each frame's buffers
  // were page-faulted in afresh: unsupersampled, 26 -> 11 ms a frame in `ijpf bench camera`
  // (BENCHMARKS.md, issue 15).
  // Blocks up to 32 MB (glibc's own ceiling for its sliding threshold) come from the heap, and
  // the heap keeps up to 32 MB of free top. A run's resident memory levels off higher (about
  // 400 MB against 220 in a soak of small hearts) and stays there: no growth.
  // IJPF_MALLOC_DEFAULTS=1 leaves glibc's thresholds alone (to measure what they cost).
  if (const char* d = std::getenv("IJPF_MALLOC_DEFAULTS"); d == nullptr || std::string(d) != "1") {
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 32 << 20);
  }
  CLI::App app{"ijpf: inverse-Jacobian particle filter for in-hand manipulation"};
  app.require_subcommand(1);
  ijpf::cli::Run run;
  ijpf::cli::add_bench(app, &run);
  ijpf::cli::add_prior(app, &run);
  ijpf::cli::add_run(app, &run);
  ijpf::cli::add_servo(app, &run);
  ijpf::cli::add_twin_server(app, &run);
  ijpf::cli::add_sweep(app, &run);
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
