// Subcommands of `ijpf`: each registers its options on the app and returns what runs it.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>

namespace ijpf::cli {

using Run = std::function<int()>;

// `ijpf bench filter`: the paper's timing of the particle filter (section IV-E).
void add_bench(CLI::App& app, Run* run);

}  // namespace ijpf::cli
