// `ijpf bench soak SCENARIO`: the same scenario run again and again in one process (seeds 1, 2,
// ...), its outputs rewritten into one folder, with the process's resident memory and open file
// descriptors after each run: a run that leaks (a renderer context, a physics world, a video
// writer, a lock) shows as growth. One JSON line at the end.
#include <dirent.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "commands.h"
#include "ijpf/scenarios/experiment.h"
#include "ijpf/scenarios/scenario.h"

namespace ijpf::cli {
namespace {

struct SoakOptions {
  std::string scenario;
  int runs = 100;
  bool video = true;
  std::string out = "runs/soak";
};

double resident_mb() {
  std::ifstream in("/proc/self/statm");
  long pages = 0, resident = 0;
  in >> pages >> resident;
  return resident * static_cast<double>(sysconf(_SC_PAGESIZE)) / (1024.0 * 1024.0);
}

int open_files() {
  int n = 0;
  if (DIR* d = opendir("/proc/self/fd")) {
    while (const dirent* e = readdir(d)) n += e->d_name[0] != '.';
    closedir(d);
  }
  return n - 1;  // the directory stream itself
}

int bench_soak(const SoakOptions& o) {
  const scenarios::Scenario base = scenarios::load_scenario(o.scenario);
  std::vector<double> rss;
  std::vector<int> fds;
  int completed = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < o.runs; ++i) {
    scenarios::Scenario sc = base;
    sc.seed = static_cast<std::uint64_t>(i + 1);
    scenarios::RunOptions ro;
    ro.out = o.out;
    ro.video = o.video;
    ro.progress = nullptr;
    const scenarios::RunReport r = scenarios::run_experiment(sc, ro);
    completed += r.exit_code == 0;
    rss.push_back(resident_mb());
    fds.push_back(open_files());
    std::fprintf(stderr, "run %d/%d (seed %d): exit %d, resident %.1f MB, %d open files\n", i + 1, o.runs, i + 1, r.exit_code,
                 rss.back(), fds.back());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Growth: the last tenth of the runs against the second tenth (the first warms caches up).
  auto mean = [](const auto& v, std::size_t a, std::size_t b) {
    double s = 0;
    for (std::size_t k = a; k < b; ++k) s += v[k];
    return b > a ? s / (b - a) : 0.0;
  };
  const std::size_t n = rss.size(), tenth = std::max<std::size_t>(1, n / 10);
  const nlohmann::json j = {{"scenario", base.name},
                            {"runs", o.runs},
                            {"completed", completed},
                            {"video", o.video},
                            {"seconds", std::round(seconds)},
                            {"resident_mb_first", rss.front()},
                            {"resident_mb_last", rss.back()},
                            {"resident_mb_max", *std::max_element(rss.begin(), rss.end())},
                            {"resident_mb_growth", mean(rss, n - tenth, n) - mean(rss, std::min(tenth, n - 1), std::min(2 * tenth, n))},
                            {"open_files_first", fds.front()},
                            {"open_files_last", fds.back()},
                            {"open_files_max", *std::max_element(fds.begin(), fds.end())}};
  std::printf("%s\n", j.dump().c_str());
  return 0;
}

}  // namespace

void add_bench_soak(CLI::App& bench, Run* run) {
  CLI::App* c = bench.add_subcommand("soak", "Run a scenario again and again in one process; memory and open files after each run");
  auto o = std::make_shared<SoakOptions>();
  c->add_option("scenario", o->scenario, "Scenario file (YAML)")->required();
  c->add_option("--runs", o->runs, "Runs")->check(CLI::Range(1, 100000))->capture_default_str();
  c->add_option("--out", o->out, "Output folder, rewritten by every run")->capture_default_str();
  c->add_flag("--no-video", [o](std::int64_t) { o->video = false; }, "Do not write tracking.mp4");
  c->callback([run, o] {
    *run = [o] {
      try {
        return bench_soak(*o);
      } catch (const scenarios::ScenarioError& e) {
        throw std::invalid_argument(e.what());
      }
    };
  });
}

}  // namespace ijpf::cli
