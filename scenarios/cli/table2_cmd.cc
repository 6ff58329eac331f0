// `ijpf bench table2`: Table II of the paper on the twin over held-out seeds, at the paper's
// settings and at the shipped ones. Each run is `ijpf run` in a process of its own (N at a
// time), in OUT/<setting>/<row>-<seed>/; then OUT/<setting>.md holds per row the runs
// completed and mean +- std over the seeds of identification moves, both stepwise readings, the
// path error and both waypoint errors, Table II beside them, and OUT/<setting>.json the same
// numbers for tools.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "commands.h"
#include "ijpf/filter/io.h"
#include "ijpf/scenarios/paper.h"
#include "ijpf/scenarios/report.h"
#include "ijpf/scenarios/scenario.h"
#include "ijpf/scenarios/sweep.h"

extern char** environ;

namespace ijpf::cli {
namespace {

namespace fs = std::filesystem;

// Table II of the paper and the scenario that reproduces each row (ijpf/scenarios/paper.h).
using Row = scenarios::PaperRow;
const auto& kRows = scenarios::kTableII;
constexpr const double* kPaperWaypoint = scenarios::kPaperWaypointMm;
constexpr const double* kPaperIdentification = scenarios::kPaperIdentification;

// The two settings. Every other setting is the scenario file's, and differs from the paper as
// the note says.
struct Setting {
  std::string name;
  std::vector<std::string> sets;
  std::string note;
};
std::vector<Setting> settings_named(const std::vector<std::string>& names) {
  const std::string common =
      "the particle filter with every move in its weights (not Algorithm 1's latest move only), 10,000 "
      "particles, convergence when three fresh moves are predicted within 25% (not equation 9's particle "
      "spread), exploratory goals within +-0.03 rad held 0.3 s before the POM is sampled, the grip guard at "
      "0.2 N m (and for the star its ceiling at 0.84 N m), steps of at most 0.02 rad every 0.12 s, shapes centred on the start, grasps closed to 50 N (the big heart 60, the star 45), "
      "each seed drawing its grasp (placement +-1.5 mm, yaw +-5 deg, pad friction and mass +-10%, servo zero "
      "offsets +-2 counts), tracker noise from 2 grey levels of pixel noise, 4096-count encoders, a 1-count "
      "deadband";
  std::vector<Setting> out;
  for (const auto& n : names) {
    if (n == "paper")
      out.push_back({"paper", {"control.tolerance_mm=1", "control.spacing_mm=0.5"},
                     "The paper's waypoint tolerance (1 mm) and spacing (0.5 mm); beyond the paper: " + common + "."});
    else if (n == "shipped")
      out.push_back({"shipped", {},
                     "The scenario files as shipped: waypoint tolerance 0.15 mm and spacing 0.05 mm (the paper: 1 mm "
                     "and 0.5 mm); " + common + "."});
    else
      throw std::invalid_argument("--settings: '" + n + "': expected paper or shipped");
  }
  return out;
}

struct Options {
  std::string seeds = "101-110";
  std::vector<std::string> settings = {"paper", "shipped"};
  std::vector<std::string> rows;  // scenario file stems (default: Table II's eight)
  int jobs = 2;
  std::string out = "runs/table2-heldout";
  std::vector<std::string> sets;
};

struct Job {
  std::string setting, row, dir;
  std::uint64_t seed = 0;
  std::vector<std::string> args;
  pid_t pid = -1;
  double started = 0, seconds = 0;
  int exit_code = -1;
};

double now_s() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// The run as a child process, its stdout and stderr into <dir>.log.
pid_t spawn(const Job& job) { return spawn_logged(job.args, job.dir + ".log", "bench table2"); }

// A count from metrics.json as text ("?" when missing or null).
std::string count_text(double v) { return std::isfinite(v) ? std::to_string(static_cast<long long>(v)) : "?"; }

// Mean and std over the seeds (ijpf/scenarios/report.h).
using Stat = scenarios::Spread;
Stat stat(const std::vector<double>& v) { return scenarios::spread(v); }
std::string pm(const Stat& s, int digits = 3) { return scenarios::mean_pm_std(s, digits); }

// The markdown table and the JSON of one setting.
void report(const Setting& st, const std::vector<const Row*>& rows, const std::vector<Job>& jobs, const Options& o,
            const std::string& command) {
  nlohmann::json summary = {{"setting", st.name}, {"sets", st.sets}, {"seeds", o.seeds}, {"rows", nlohmann::json::array()}};
  std::ostringstream md;
  char date[32];
  const std::time_t t = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&t));
  md << "# Table II on the twin, seeds " << o.seeds << ": " << st.name << " settings\n\n"
     << "`" << command << "` (" << date << ", " << machine() << ", " << o.jobs << " runs at once). " << st.note;
  if (!o.sets.empty()) {
    md << " In every run, also:";
    for (const auto& x : o.sets) md << " `" << x << "`";
    md << ".";
  }
  md << "\n\n"
     << "Per row: runs that reached every waypoint, then mean +- std over those runs (seeds) of each run's figure: "
        "identification moves; the stepwise error per axis in both readings (docs/scenarios.md: `step_result`, the goal "
        "a step aimed at against the POM after it; `lag`, the goal chosen against the POM before it); the path error; "
        "the waypoint error at the shape's defining points (section IV-D) and at every resampled waypoint. Table II's "
        "mean +- std (over the steps of one trial) beside. mm.\n\n"
     << "| row | completed | moves | step_result x y z | lag x y z | paper x y z | at or below the paper: step_result / lag | "
        "path error | waypoint error (segment ends) | waypoint error (every waypoint) |\n"
     << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  std::vector<double> all_moves;
  double icra_n = 0, icra_sum = 0, icra_sq = 0;  // pooled over the ICRA rows' segment ends
  std::vector<std::string> failures;
  for (const Row* row : rows) {
    std::vector<nlohmann::json> ok;
    int total = 0;
    for (const Job& j : jobs) {
      if (j.setting != st.name || j.row != row->file) continue;
      ++total;
      std::ifstream in(j.dir + "/metrics.json");
      nlohmann::json m;
      if (in) m = nlohmann::json::parse(in, nullptr, false);
      if (j.exit_code == 0 && m.is_object()) {
        ok.push_back(m);
      } else {
        std::string why = m.is_object() && m["stopped"].is_string() ? m["stopped"].get<std::string>()
                          : m.is_object() ? count_text(json_number(m, {"waypoints_reached"})) + " of " +
                                                count_text(json_number(m, {"waypoints_total"})) + " waypoints reached"
                                          : "no metrics.json (exit " + std::to_string(j.exit_code) + ", see " + j.dir + ".log)";
        failures.push_back(std::string(row->label) + " seed " + std::to_string(j.seed) + ": " + why);
      }
    }
    auto col = [&](std::initializer_list<const char*> path) {
      std::vector<double> v;
      for (const auto& m : ok) v.push_back(json_number(m, path));
      return stat(v);
    };
    const Stat moves = col({"identification", "iterations"});
    for (const auto& m : ok) all_moves.push_back(json_number(m, {"identification", "iterations"}));
    Stat sr[3], lag[3];
    const char* axes[3] = {"x", "y", "z"};
    std::string below_sr, below_lag;
    for (int a = 0; a < 3; ++a) {
      sr[a] = col({"stepwise_error_mm", "step_result", axes[a], "mean"});
      lag[a] = col({"stepwise_error_mm", "lag", axes[a], "mean"});
      below_sr += std::string(a ? " " : "") + (sr[a].n && sr[a].mean <= row->mean[a] ? axes[a] : "-");
      below_lag += std::string(a ? " " : "") + (lag[a].n && lag[a].mean <= row->mean[a] ? axes[a] : "-");
    }
    const std::string below = below_sr + " / " + below_lag;
    const Stat path = col({"path_error_mm", "mean"});
    const Stat ends = col({"waypoint_error_mm", "mean"});
    const Stat every = col({"resampled_waypoint_error_mm", "mean"});
    if (row->icra)
      for (const auto& m : ok) {
        const double n = json_number(m, {"waypoint_error_mm", "count"}), mu = json_number(m, {"waypoint_error_mm", "mean"}),
                     sd = json_number(m, {"waypoint_error_mm", "std"});
        if (n > 0 && std::isfinite(mu) && std::isfinite(sd)) icra_n += n, icra_sum += n * mu, icra_sq += n * (sd * sd + mu * mu);
      }
    auto three = [](const Stat* s) { return pm(s[0]) + ", " + pm(s[1]) + ", " + pm(s[2]); };
    char paper[96];
    std::snprintf(paper, sizeof paper, "%.3f +- %.3f, %.3f +- %.3f, %.3f +- %.3f", row->mean[0], row->std[0], row->mean[1],
                  row->std[1], row->mean[2], row->std[2]);
    md << "| " << row->label << " | " << ok.size() << "/" << total << " | " << pm(moves, 1) << " | " << three(sr) << " | "
       << three(lag) << " | " << paper << " | " << below << " | " << pm(path) << " | " << pm(ends) << " | " << pm(every) << " |\n";
    nlohmann::json r = {{"row", row->label}, {"scenario", row->file}, {"completed", ok.size()}, {"runs", total}};
    auto js = [](const Stat& s) { return s.n ? nlohmann::json{{"mean", s.mean}, {"std", s.std}} : nlohmann::json(); };
    r["moves"] = js(moves);
    for (int a = 0; a < 3; ++a) {
      r["step_result_mm"][axes[a]] = js(sr[a]);
      r["lag_mm"][axes[a]] = js(lag[a]);
      r["paper_mm"][axes[a]] = {{"mean", row->mean[a]}, {"std", row->std[a]}};
    }
    r["path_error_mm"] = js(path);
    r["at_or_below_paper"] = {{"step_result", below_sr}, {"lag", below_lag}};
    r["waypoint_error_mm"] = js(ends);
    r["resampled_waypoint_error_mm"] = js(every);
    summary["rows"].push_back(r);
  }
  const Stat moves = stat(all_moves);
  md << "\nIdentification over the completed runs: " << pm(moves, 2) << " moves (paper, section IV-A: "
     << kPaperIdentification[0] << " +- " << kPaperIdentification[1] << ").";
  if (icra_n > 0) {
    const double mu = icra_sum / icra_n, sd = std::sqrt(std::max(0.0, icra_sq / icra_n - mu * mu));
    char b[256];
    std::snprintf(b, sizeof b, " Waypoint error at the ICRA letters' segment ends, pooled from each run's count, mean and std: %.3f +- %.3f mm over %d points (paper, section IV-D: %.3f +- %.3f).",
                  mu, sd, static_cast<int>(icra_n), kPaperWaypoint[0], kPaperWaypoint[1]);
    md << b;
    summary["icra_waypoint_error_mm"] = {{"mean", mu}, {"std", sd}, {"count", icra_n}};
  }
  md << "\n";
  if (!failures.empty()) {
    md << "\nRuns that did not complete:\n";
    for (const auto& f : failures) md << "- " << f << "\n";
  }
  summary["identification_moves"] = {{"mean", moves.mean}, {"std", moves.std}};
  summary["failures"] = failures;
  filter::write_file_atomically(o.out + "/" + st.name + ".md", md.str());
  filter::write_file_atomically(o.out + "/" + st.name + ".json", summary.dump(2) + "\n");
}

// Seconds of work left: each run not finished is expected to take what finished runs of its row
// and setting took (else of its setting, else of any), less what it has run already.
double time_left(const std::vector<Job>& jobs, double now) {
  auto mean_of = [&](auto same) {
    double sum = 0;
    int n = 0;
    for (const Job& j : jobs)
      if (j.exit_code >= 0 && same(j)) sum += j.seconds, ++n;
    return n ? sum / n : NAN;
  };
  double left = 0;
  for (const Job& j : jobs) {
    if (j.exit_code >= 0) continue;
    double expect = mean_of([&](const Job& d) { return d.setting == j.setting && d.row == j.row; });
    if (!std::isfinite(expect)) expect = mean_of([&](const Job& d) { return d.setting == j.setting; });
    if (!std::isfinite(expect)) expect = mean_of([](const Job&) { return true; });
    if (!std::isfinite(expect)) expect = 0;
    left += std::max(0.0, expect - (j.pid > 0 ? now - j.started : 0.0));
  }
  return left;
}

int bench_table2(const Options& o, const std::string& command) {
  const std::vector<std::uint64_t> seeds = scenarios::parse_seeds(o.seeds, "--seeds");
  const std::vector<Setting> settings = settings_named(o.settings);
  std::vector<const Row*> rows;
  for (const Row& r : kRows)
    if (o.rows.empty() || std::find(o.rows.begin(), o.rows.end(), r.file) != o.rows.end()) rows.push_back(&r);
  for (const auto& r : o.rows)
    if (std::none_of(std::begin(kRows), std::end(kRows), [&](const Row& k) { return r == k.file; }))
      throw std::invalid_argument("--rows: '" + r + "': not a Table II scenario (icra_i, icra_c, icra_r, icra_a, heart_big, heart_small, star_pear, brush)");
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  std::vector<Job> jobs;
  for (const Setting& st : settings)
    for (const Row* row : rows)
      for (std::uint64_t seed : seeds) {
        Job j;
        j.setting = st.name;
        j.row = row->file;
        j.seed = seed;
        j.dir = o.out + "/" + st.name + "/" + row->file + "-" + std::to_string(seed);
        const std::string scenario = scenarios::repository_root() + "/scenarios/" + row->file + ".yaml";
        j.args = {self, "run", scenario, "--seed", std::to_string(seed), "--no-video", "--quiet", "--out", j.dir};
        for (const auto& s : st.sets) j.args.insert(j.args.end(), {"--set", s});
        for (const auto& s : o.sets) j.args.insert(j.args.end(), {"--set", s});
        jobs.push_back(j);
      }
  for (const Setting& st : settings) fs::create_directories(o.out + "/" + st.name);
  std::fprintf(stderr, "bench table2: %zu runs (%zu settings x %zu rows x %zu seeds), %d at once, into %s/\n", jobs.size(),
               settings.size(), rows.size(), seeds.size(), o.jobs, o.out.c_str());
  std::size_t next = 0, done = 0;
  std::map<pid_t, std::size_t> running;
  // Should this loop throw, the runs it started are stopped and reaped, not left behind.
  struct Reaper {
    std::map<pid_t, std::size_t>& running;
    ~Reaper() {
      for (const auto& [pid, job] : running) kill(pid, SIGTERM);
      for (const auto& [pid, job] : running) waitpid(pid, nullptr, 0);
    }
  } reaper{running};
  while (done < jobs.size()) {
    while (running.size() < static_cast<std::size_t>(o.jobs) && next < jobs.size()) {
      fs::remove_all(jobs[next].dir);
      jobs[next].pid = spawn(jobs[next]);
      jobs[next].started = now_s();
      running[jobs[next].pid] = next;
      ++next;
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) throw std::runtime_error(std::string("bench table2: waitpid: ") + std::strerror(errno));
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    Job& j = jobs[it->second];
    running.erase(it);
    j.seconds = now_s() - j.started;
    j.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    ++done;
    std::string what = "no metrics.json";
    std::ifstream in(j.dir + "/metrics.json");
    if (in) {
      const nlohmann::json m = nlohmann::json::parse(in, nullptr, false);
      if (m.is_object())
        what = count_text(json_number(m, {"waypoints_reached"})) + "/" + count_text(json_number(m, {"waypoints_total"})) + " waypoints, " +
               count_text(json_number(m, {"identification", "iterations"})) + " moves";
    }
    const double left = time_left(jobs, now_s()) / o.jobs;
    std::fprintf(stderr, "[%3zu/%zu] %s %s seed %llu: %s, %.0f s, exit %d; about %.0f min left\n", done, jobs.size(),
                 j.setting.c_str(), j.row.c_str(), static_cast<unsigned long long>(j.seed), what.c_str(), j.seconds,
                 j.exit_code, left / 60);
  }
  for (const Setting& st : settings) {
    report(st, rows, jobs, o, command);
    std::fprintf(stderr, "bench table2: %s/%s.md\n", o.out.c_str(), st.name.c_str());
  }
  const bool all = std::all_of(jobs.begin(), jobs.end(), [](const Job& j) { return j.exit_code == 0; });
  std::printf("%s\n", nlohmann::json{{"runs", jobs.size()},
                                     {"completed", std::count_if(jobs.begin(), jobs.end(), [](const Job& j) { return j.exit_code == 0; })},
                                     {"out", o.out}}.dump().c_str());
  return all ? 0 : 1;
}

}  // namespace

void add_bench_table2(CLI::App& bench, Run* run) {
  CLI::App* c = bench.add_subcommand("table2", "Table II on the twin over held-out seeds, at the paper's and the shipped settings");
  auto o = std::make_shared<Options>();
  c->add_option("--seeds", o->seeds, "Seeds: N, N-M or N,M,... (101-110 are held out: report on them, never tune on them)")->capture_default_str();
  c->add_option("--settings", o->settings, "paper (1 mm tolerance, 0.5 mm spacing) and/or shipped")
      ->check(CLI::IsMember({"paper", "shipped"}))->capture_default_str();
  c->add_option("--rows", o->rows, "Table II scenarios to run (default all eight), e.g. icra_c heart_small");
  c->add_option("--jobs", o->jobs, "Runs at once")->check(CLI::Range(1, 256))->capture_default_str();
  c->add_option("--out", o->out, "Output folder: <setting>/<row>-<seed>/, <setting>.md, <setting>.json")->capture_default_str();
  c->add_option("--set", o->sets, "Override a scenario key in every run: key=value");
  c->callback([run, o, c] {
    std::string command = "ijpf bench table2";
    for (const auto& opt : c->get_options())
      if (!opt->get_lnames().empty() && opt->count() > 0)
        for (const auto& v : opt->results()) command += " --" + opt->get_lnames()[0] + " " + v;
    *run = [o, command] { return bench_table2(*o, command); };
  });
}

}  // namespace ijpf::cli
