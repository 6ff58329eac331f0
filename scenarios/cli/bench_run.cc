// `ijpf bench run SCENARIO`: a whole run on the twin, timed by phase (the grasp, identification,
// the path) and, within them, by part (physics, the palm view's render, tracking, the estimator,
// the recorders and the outside view they render for the video). Sim time over wall time for
// each phase and the whole run, pinned to one core by default (llvmpipe's and OpenCV's threads
// share it), with and without the video. The run's outputs go to a scratch folder. One JSON line
// last.
#include <sched.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "commands.h"
#include "ijpf/hal/profile.h"
#include "ijpf/scenarios/experiment.h"
#include "ijpf/scenarios/scenario.h"

namespace ijpf::cli {
namespace {

namespace profile = hal::profile;
using Clock = std::chrono::steady_clock;

struct BenchRunOptions {
  std::string scenario;
  std::vector<std::string> sets;
  std::uint64_t seed = 1;
  std::string video = "both";  // off, on, both
  int cpu = -1;                // -1: the first CPU this process may run on; -2: unpinned
  std::string out = "runs/bench-run";
  bool full_frame = false;  // the tracker searches every frame whole
  bool whole_frames = false;  // the twin renders every frame whole, not the tracker's window only
  bool quiet = false;
};

// The phase boundaries, seen from the loop: the first sample ends the grasp (configure), the
// estimate ends identification, the path's end ends the run.
class PhaseClock : public scenarios::Observer {
 public:
  struct Mark {
    double wall = 0, sim = 0;
    profile::Totals parts;
  };
  explicit PhaseClock(Clock::time_point start) : start_(start) {}
  void on_sample(const scenarios::Sample& s) override {
    sim_ = s.reading.stamp;
    if (!grasped_) grasped_ = mark();
  }
  void on_identified(const scenarios::Identification&) override { identified_ = mark(); }
  void on_path_end(const scenarios::FollowResult&) override { ended_ = mark(); }
  std::optional<Mark> grasped_, identified_, ended_;

 private:
  Mark mark() const {
    return {std::chrono::duration<double>(Clock::now() - start_).count(), sim_, profile::totals()};
  }
  Clock::time_point start_;
  double sim_ = 0;
};

double r3(double v) { return std::round(v * 1e3) / 1e3; }
double r1(double v) { return std::round(v * 10) / 10; }

nlohmann::json one_run(const scenarios::Scenario& sc, bool video, const BenchRunOptions& o) {
  scenarios::RunOptions ro;
  ro.out = o.out;
  ro.search_near_last = !o.full_frame;
  ro.windowed_reads = !o.whole_frames;
  ro.video = video;
  ro.progress = o.quiet ? nullptr : stderr;  // the run's own progress (identification, waypoints)
  profile::reset();
  profile::enable(true);
  const Clock::time_point t0 = Clock::now();
  PhaseClock clock(t0);
  ro.observers.push_back(&clock);
  const scenarios::RunReport r = scenarios::run_experiment(sc, ro);
  profile::enable(false);
  if (!clock.grasped_ || !clock.identified_ || !clock.ended_)
    throw std::runtime_error(sc.name + ": the run ended before its path (" + r.outcome.message + "); nothing to time");
  const PhaseClock::Mark zero{0, 0, profile::Totals{}};
  const PhaseClock::Mark* marks[] = {&zero, &*clock.grasped_, &*clock.identified_, &*clock.ended_};
  const char* phases[] = {"grasp", "identification", "path"};
  nlohmann::json j{{"video", video}, {"exit_code", r.exit_code}};
  std::fprintf(stderr, "%s, video %s: exit %d\n", sc.name.c_str(), video ? "on" : "off", r.exit_code);
  std::fprintf(stderr, "  %-15s %8s %8s %7s  %s\n", "phase", "sim s", "wall s", "x real", "wall s by part (calls)");
  auto row = [&](const char* name, const PhaseClock::Mark& a, const PhaseClock::Mark& b) {
    const double sim = b.sim - a.sim, wall = b.wall - a.wall;
    const profile::Totals d = b.parts - a.parts;
    nlohmann::json p{{"phase", name}, {"sim_s", r3(sim)}, {"wall_s", r3(wall)}, {"realtime_factor", r1(sim / wall)}};
    std::string parts;
    double timed = 0;
    for (int k = 0; k < static_cast<int>(profile::Part::kCount); ++k) {
      const auto part = static_cast<profile::Part>(k);
      p["parts"][profile::name(part)] = {{"wall_s", r3(d[part])}, {"calls", d.count(part)}};
      if (part != profile::Part::kOutsideRender) timed += d[part];  // the outside view is inside the recorders
      if (d.count(part) == 0) continue;
      char b2[96];
      std::snprintf(b2, sizeof b2, "%s %.3f (%ld)  ", profile::name(part), d[part], d.count(part));
      parts += b2;
    }
    p["other_wall_s"] = r3(wall - timed);
    std::fprintf(stderr, "  %-15s %8.2f %8.2f %7.1f  %sother %.3f\n", name, sim, wall, sim / wall, parts.c_str(), wall - timed);
    return p;
  };
  for (int k = 0; k < 3; ++k) j["phases"].push_back(row(phases[k], *marks[k], *marks[k + 1]));
  j["whole"] = row("whole run", zero, *clock.ended_);
  return j;
}

int bench_run(const BenchRunOptions& o) {
  scenarios::Scenario sc = scenarios::load_scenario(o.scenario, o.sets);
  sc.seed = o.seed;
  // One core: the run's own threads (the filter's, llvmpipe's, OpenCV's) share it.
  int pinned = -2;
  if (o.cpu != -2) {
    cpu_set_t allowed;
    CPU_ZERO(&allowed);
    if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) throw std::runtime_error("sched_getaffinity failed");
    pinned = o.cpu;
    if (pinned == -1)
      for (int c = 0; c < CPU_SETSIZE && pinned < 0; ++c)
        if (CPU_ISSET(c, &allowed)) pinned = c;
    if (pinned < 0 || pinned >= CPU_SETSIZE || !CPU_ISSET(pinned, &allowed))
      throw std::invalid_argument("--cpu " + std::to_string(o.cpu) + ": not a CPU this process may run on");
    cpu_set_t one;
    CPU_ZERO(&one);
    CPU_SET(pinned, &one);
    if (sched_setaffinity(0, sizeof one, &one) != 0) throw std::runtime_error("sched_setaffinity failed");
  }
  std::vector<bool> videos;
  if (o.video != "on") videos.push_back(false);
  if (o.video != "off") videos.push_back(true);
  const char* md = std::getenv("IJPF_MALLOC_DEFAULTS");
  nlohmann::json all{{"scenario", sc.name},
                     {"seed", sc.seed},
                     {"cpu", pinned == -2 ? nlohmann::json(nullptr) : nlohmann::json(pinned)},
                     {"tracker_search", o.full_frame ? "full frame" : "near the last find"},
                     {"palm_frames", o.whole_frames || o.full_frame ? "whole" : "the tracker's window without a video"},
                     {"malloc", md && std::string(md) == "1" ? "glibc defaults" : "ijpf's thresholds"}};
  for (bool v : videos) all["runs"].push_back(one_run(sc, v, o));
  std::printf("%s\n", all.dump().c_str());
  return 0;
}

}  // namespace

void add_bench_run(CLI::App& bench, Run* run) {
  CLI::App* c = bench.add_subcommand("run", "A whole run on the twin, timed by phase and part: sim time over wall time, one core");
  auto o = std::make_shared<BenchRunOptions>();
  c->add_option("scenario", o->scenario, "Scenario file (YAML)")->required();
  c->add_option("--set", o->sets, "Override a scenario key: key=value");
  add_seed_option(c, &o->seed, "Seed");
  c->add_option("--video", o->video, "Runs without the video, with it, or both")
      ->check(CLI::IsMember({"off", "on", "both"}))
      ->capture_default_str();
  c->add_option("--cpu", o->cpu, "CPU to pin the run to (-1: the first allowed; -2: not pinned)")
      ->check(CLI::Range(-2, CPU_SETSIZE - 1))
      ->capture_default_str();
  c->add_option("--out", o->out, "Scratch output folder, rewritten by each run")->capture_default_str();
  c->add_flag("--quiet", o->quiet, "Only the tables on stderr, not the runs' progress");
  c->add_flag("--full-frame", o->full_frame, "The tracker searches every frame whole, not first around its last find");
  c->add_flag("--whole-frames", o->whole_frames,
              "The twin renders every palm frame whole, not only the tracker's window (as with a video)");
  c->callback([run, o] {
    *run = [o] {
      try {
        return bench_run(*o);
      } catch (const scenarios::ScenarioError& e) {
        throw std::invalid_argument(e.what());
      }
    };
  });
}

}  // namespace ijpf::cli
