// Subcommands of `ijpf`: each registers its options on the app and returns what runs it.
#pragma once

#include <sys/types.h>

#include <CLI/CLI.hpp>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ijpf/scenarios/process.h"

namespace ijpf::cli {

using Run = std::function<int()>;

// A --seed option parsed strictly: a whole number from 0 to 2^64 - 1 or a usage error (exit 2)
// naming the option. CLI11's own conversion wraps -1 to 2^64 - 1.
CLI::Option* add_seed_option(CLI::App* app, std::uint64_t* seed, const std::string& description);

// `ijpf bench filter`: the paper's timing of the particle filter (section IV-E).
void add_bench(CLI::App& app, Run* run);
// `ijpf bench twin`, under the bench subcommand.
void add_bench_twin(CLI::App& bench, Run* run);
// `ijpf run`: a scenario end to end.
void add_run(CLI::App& app, Run* run);
// `ijpf prior`: the prior of inverse Jacobians from the kinematic model (section III-C).
void add_prior(CLI::App& app, Run* run);
// `ijpf bench camera`, under the bench subcommand.
void add_bench_camera(CLI::App& bench, Run* run);

// `ijpf servo-emulator` and `ijpf servo-check`.
void add_servo(CLI::App& app, Run* run);
// `ijpf bench dynamixel`, under the bench subcommand.
void add_bench_dynamixel(CLI::App& bench, Run* run);
// `ijpf bench table2`: Table II over held-out seeds, both settings.
void add_bench_table2(CLI::App& bench, Run* run);
// `ijpf bench soak`: one scenario again and again in one process, memory and open files.
void add_bench_soak(CLI::App& bench, Run* run);
// Child processes, metrics.json's numbers, the machine's description: ijpf/scenarios/process.h.
using scenarios::json_number;
using scenarios::machine;
using scenarios::spawn_logged;

// `ijpf bench hil`: scenarios through the twin server and the Dynamixel backend, beside --hal sim.
void add_bench_hil(CLI::App& bench, Run* run);
// `ijpf twin-server`: the twin behind a servo bus and a camera stream.
void add_twin_server(CLI::App& app, Run* run);
// `ijpf bench run`: a whole run on the twin, timed by phase and part.
void add_bench_run(CLI::App& bench, Run* run);
// `ijpf sweep`, `ijpf sweep-task` and `ijpf report` (docs/sweeps.md).
void add_sweep(CLI::App& app, Run* run);

}  // namespace ijpf::cli
