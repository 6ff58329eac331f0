// `ijpf report DIR` (issue 17): every run under a sweep's folder (or any folder of runs) summed
// up per scenario and per group of overrides: a markdown table and CSVs, the paper's Table II
// beside its rows, and plots of the spread over seeds. docs/sweeps.md describes the files.
#pragma once

#include <cmath>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace ijpf::scenarios {

// Mean and std (population: the spread over the seeds themselves) of the finite values, and
// how many there were.
struct Spread {
  double mean = NAN, std = NAN;
  int n = 0;
};
Spread spread(const std::vector<double>& values);
// "0.123 +- 0.045" (`digits` after the point), "-" when there were none.
std::string mean_pm_std(const Spread& s, int digits = 3);

// One run as the report sees it.
struct ReportRun {
  std::string id;        // its folder relative to DIR
  std::string group;     // a sweep's group (variant, grid point); else the folder above the run's
  std::string scenario;  // metrics.json's scenario name, else the file's stem
  std::string stem;      // the scenario file's stem when known (a sweep's manifest), else empty
  std::uint64_t seed = 0;
  nlohmann::json metrics;  // null when there is none
  int exit_code = -1;      // from the sweep's result record; -1 when unknown
  std::vector<std::string> stderr_tail;
  // "completed" (every waypoint reached), "incomplete" (it ran, and stopped or missed
  // waypoints), "failed" (no metrics, or an exit code other than 0 and 1), "not run".
  std::string status;
  std::string why;  // for every status but completed
};

// The runs under `dir`: a sweep's (dir/manifest.json: every run it lists, run or not), or else
// every metrics.json below it.
std::vector<ReportRun> collect_runs(const std::string& dir);

struct ReportFiles {
  int runs = 0, completed = 0, incomplete = 0, failed = 0, not_run = 0;
  std::string markdown, csv, runs_csv;  // the files written
  std::vector<std::string> plots;
};
// Writes dir/report.md, dir/report.csv (a line per scenario and group), dir/runs.csv (a line per
// run) and dir/report/<figure>.png. `command` is quoted in report.md's first line.
ReportFiles write_report(const std::string& dir, const std::string& command);

}  // namespace ijpf::scenarios
