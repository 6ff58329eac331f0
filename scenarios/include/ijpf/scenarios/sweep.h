// Sweeps (issue 17): a sweep file names scenarios, seeds and overrides; it expands to runs of
// `ijpf run`, each a process of its own with its own folder under the sweep's folder, listed in
// OUT/manifest.json before any of them starts. docs/sweeps.md has the file's keys and the layout.
//
// A bad sweep file is a ScenarioError whose one-line message names the sweep file and the key
// (the CLI exits 2 and writes or submits nothing).
#pragma once

#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

namespace ijpf::scenarios {

// Seeds as text: N, N-M or a list of those joined by commas ("101-110", "1,2,5-7"). An
// std::invalid_argument starting with `what` otherwise (none, a sign, a range backwards or of
// more than 100,000 seeds).
std::vector<std::uint64_t> parse_seeds(const std::string& text, const std::string& what);

// One run of a sweep.
struct SweepRun {
  int index = 0;            // its place in the manifest (a Slurm array task's index)
  std::string id;           // stable: "<group>/<stem>-<seed>"; also its folder under the sweep's
  std::string group;        // the variant and the grid point, e.g. "paper" or "filter.particles=1000"
  std::string scenario;     // the scenario file, absolute
  std::string stem;         // its file name without .yaml (Table II's rows are named so)
  std::uint64_t seed = 0;
  std::vector<std::pair<std::string, std::string>> overrides;  // key, value: the variant's, the grid's, then `set`
  std::vector<std::string> args;  // `ijpf run` arguments after the program: the scenario, --seed, --out, --set ...
  // The resolved settings: the scenario as `ijpf run` reads it, overrides applied (YAML), the
  // seed and the run's options. A folder holding a complete run of other settings is rerun.
  nlohmann::json settings;
};

struct Sweep {
  std::string file;  // the sweep file
  std::string name;
  std::string out;   // the sweep's folder, absolute
  std::vector<SweepRun> runs;
};

// Reads, validates and expands a sweep file. Every run's scenario is loaded with its overrides
// (so an unknown key, a bad value or a missing scenario is found here, before anything runs).
// `out` is the sweep's folder (empty: runs/<name>): each run's --out is out/<id>.
Sweep load_sweep(const std::string& file, const std::string& out = "");

// The manifest (OUT/manifest.json): the sweep file, its name, and per run index, id, group,
// scenario, stem, seed, overrides, args, settings and status (pending until a run ends).
nlohmann::json sweep_manifest(const Sweep& sweep);
// The runs back from a manifest (an error naming the file when it is not one); `out` is the
// manifest's folder, wherever the sweep was written from.
Sweep read_manifest(const std::string& manifest_file);

// What one run left behind: OUT/<id>.result.json, written by the task that ran it.
struct RunResult {
  bool present = false;
  int exit_code = -1;        // the run's exit code; 128 + N when signal N ended it
  double seconds = 0;
  std::vector<std::string> stderr_tail;  // its log's last lines
  nlohmann::json settings;
};
RunResult read_result(const std::string& out, const SweepRun& run);
// Done for these settings: a result with the same settings and exit code 0 or 1 (the run went to
// its end; 1 means a waypoint or convergence was missed, which running again would not change),
// and a metrics.json that is a whole JSON object. Anything else (no result, other settings, an
// interrupted or failed run, a metrics.json cut short) is run again.
bool run_complete(const std::string& out, const SweepRun& run);

// Runs one run (what a Slurm array task or a local worker does): skips it if complete, else
// clears its folder, runs `program` with the run's args, its stdout and stderr into
// OUT/<id>.log, and writes OUT/<id>.result.json. With `forward_signals`, SIGINT and SIGTERM
// received here are passed on to the run once each (a local sweep stops its runs so; under
// Slurm, scancel signals every process of the task itself). Returns the run's exit code (0 when
// skipped) and says on `log` (if not null) what it did.
int run_sweep_task(const std::string& program, const std::string& out, const SweepRun& run, bool forward_signals,
                   std::FILE* log);

}  // namespace ijpf::scenarios
