// `ijpf sweep SWEEP.yaml`: a sweep's runs on this machine (--backend local, N at a time) or as a
// Slurm job array (--backend slurm); `ijpf sweep-task OUT INDEX`: one of its runs (what each
// array task and each local worker runs); `ijpf report DIR`: the tables and plots of a sweep or
// of any folder of runs. docs/sweeps.md.
#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <thread>

#include "commands.h"
#include "ijpf/filter/io.h"
#include "ijpf/scenarios/report.h"
#include "ijpf/scenarios/scenario.h"
#include "ijpf/scenarios/sweep.h"

namespace ijpf::cli {
namespace {

namespace fs = std::filesystem;
using scenarios::ScenarioError;
using scenarios::Sweep;
using scenarios::SweepRun;

struct Options {
  std::string file;
  std::string out;  // default runs/<name>
  std::string backend = "local";
  int jobs = 2;
  bool dry_run = false;
  // Slurm
  std::string partition, time_limit, mem;
  int max_parallel = 0;  // the array's %M (0: no limit)
  std::vector<std::string> sbatch_args;
  std::string ijpf;  // the binary on the nodes (default: this one)
  std::string dependency = "afterany";
  bool wait = false;
};

std::atomic<int> g_signals{0};
std::atomic<int> g_last_signal{0};
extern "C" void on_sweep_signal(int sig) {
  g_last_signal = sig;
  ++g_signals;
}

std::string self_path() { return fs::read_symlink("/proc/self/exe").string(); }

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// The sweep's folder, held by this process for as long as it runs: a second sweep into the same
// folder would clear runs the first is writing.
class SweepLock {
 public:
  explicit SweepLock(const std::string& out) {
    const std::string file = out + "/.ijpf-sweep-lock";
    fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw std::invalid_argument(out + ": cannot write here (" + std::strerror(errno) + ")");
    if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      char pid[32] = "";
      const ssize_t n = ::pread(fd_, pid, sizeof pid - 1, 0);
      ::close(fd_);
      throw std::invalid_argument(out + ": another sweep is running into this folder" +
                                  (n > 0 ? std::string(" (PID ") + std::string(pid, static_cast<std::size_t>(n)) + ")" : std::string()));
    }
    const std::string me = std::to_string(::getpid());
    if (::ftruncate(fd_, 0) == 0 && ::pwrite(fd_, me.data(), me.size(), 0) < 0) {
      // The PID is for messages only.
    }
  }
  ~SweepLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  SweepLock(const SweepLock&) = delete;
  SweepLock& operator=(const SweepLock&) = delete;

 private:
  int fd_ = -1;
};

Sweep load(const Options& o, std::string* out) {
  Sweep sw = scenarios::load_sweep(o.file, o.out);
  *out = sw.out;
  return sw;
}

void write_manifest(const Sweep& sw, const std::string& out, const std::map<int, std::string>& status,
                    const nlohmann::json& extra = nullptr) {
  nlohmann::json m = scenarios::sweep_manifest(sw);
  for (auto& r : m["runs"]) {
    const auto it = status.find(r["index"].get<int>());
    if (it != status.end()) r["status"] = it->second;
  }
  if (extra.is_object())
    for (const auto& [k, v] : extra.items()) m[k] = v;
  filter::write_file_atomically(out + "/manifest.json", m.dump(1) + "\n");
}

std::string status_of(const std::string& out, const SweepRun& r) {
  if (scenarios::run_complete(out, r)) return "complete";
  const scenarios::RunResult res = scenarios::read_result(out, r);
  if (!res.present || res.settings != r.settings) return "pending";
  if (res.exit_code >= 128) return "stopped (exit " + std::to_string(res.exit_code) + ")";
  return "failed (exit " + std::to_string(res.exit_code) + ")";
}

int report_now(const std::string& out, const std::string& command) {
  const scenarios::ReportFiles f = scenarios::write_report(out, command);
  std::fprintf(stderr, "sweep: %s (%d runs: %d completed, %d ran without completing, %d failed, %d not run)\n", f.markdown.c_str(),
               f.runs, f.completed, f.incomplete, f.failed, f.not_run);
  return 0;
}

int sweep_local(const Options& o, const std::string& command) {
  std::string out;
  const Sweep sw = load(o, &out);
  fs::create_directories(out);
  SweepLock lock(out);
  std::map<int, std::string> status;
  std::vector<int> todo;
  for (const SweepRun& r : sw.runs) {
    status[r.index] = status_of(out, r);
    if (status[r.index] != "complete") todo.push_back(r.index);
  }
  write_manifest(sw, out, status, {{"backend", "local"}, {"command", command}});
  const std::size_t skipped = sw.runs.size() - todo.size();
  std::fprintf(stderr, "sweep %s: %zu runs, %zu complete already, %zu to run, %d at once, into %s/\n", sw.name.c_str(), sw.runs.size(),
               skipped, todo.size(), o.jobs, out.c_str());
  struct sigaction sa{}, old_int{}, old_term{};
  sa.sa_handler = on_sweep_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  g_signals = 0;
  const std::string self = self_path();
  std::map<pid_t, int> running;  // pid -> run index
  std::map<int, double> started;
  // Should this loop throw, the runs it started are stopped and reaped, not left behind.
  struct Reaper {
    std::map<pid_t, int>& running;
    ~Reaper() {
      for (const auto& [pid, i] : running) ::kill(pid, SIGTERM);
      for (const auto& [pid, i] : running) ::waitpid(pid, nullptr, 0);
    }
  } reaper{running};
  auto now = [] { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); };
  std::size_t next = 0, done = 0, failed = 0;
  int passed_on = 0;
  double busy = 0;  // seconds of runs finished in this sitting
  std::map<std::string, std::pair<double, int>> by_stem;  // scenario -> seconds, runs finished
  while (done < todo.size() && !(g_signals > 0 && running.empty())) {
    while (g_signals == 0 && running.size() < static_cast<std::size_t>(o.jobs) && next < todo.size()) {
      const SweepRun& r = sw.runs[static_cast<std::size_t>(todo[next])];
      // Each task in a process group of its own: a Ctrl-C reaches this process only, which passes
      // it on once (a run stopped twice would stop at once instead of writing what it did).
      // Its stop signals blocked until it has its handlers (it unblocks them): a Ctrl-C while it
      // starts up is held, not fatal.
      const pid_t pid = scenarios::spawn({self, "sweep-task", out, std::to_string(r.index), "--forward-signals"},
                                         scenarios::Spawn{"", true, true}, "sweep");
      running[pid] = r.index;
      started[r.index] = now();
      status[r.index] = "running";
      ++next;
    }
    // Polled rather than a blocking waitpid, so that a Ctrl-C landing anywhere (also while a run
    // was being started, or just before the wait would begin) is passed on within 20 ms.
    int st = 0;
    pid_t pid = 0;
    for (;;) {
      for (; passed_on < g_signals; ++passed_on) {
        std::fprintf(stderr, "sweep: %s: stopping the %zu running runs (their outputs are kept); run the same command again to resume\n",
                     g_last_signal == SIGINT ? "SIGINT" : "SIGTERM", running.size());
        for (const auto& [p, i] : running) ::kill(p, g_last_signal);
      }
      pid = ::waitpid(-1, &st, WNOHANG);
      if (pid > 0) break;
      if (pid < 0 && errno != EINTR) throw std::runtime_error(std::string("sweep: waitpid: ") + std::strerror(errno));
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const int index = it->second;
    running.erase(it);
    const SweepRun& r = sw.runs[static_cast<std::size_t>(index)];
    const double seconds = now() - started[index];
    busy += seconds;
    ++done;
    status[index] = status_of(out, r);
    if (status[index] != "complete") ++failed;
    write_manifest(sw, out, status, {{"backend", "local"}, {"command", command}});
    const nlohmann::json m = scenarios::read_json_file(out + "/" + r.id + "/metrics.json");
    std::string what = status[index];
    if (m.is_object()) {
      auto count = [&](std::initializer_list<const char*> p) {
        const double v = json_number(m, p);
        return std::isfinite(v) ? std::to_string(static_cast<long long>(v)) : std::string("?");
      };
      what += ", " + count({"waypoints_reached"}) + "/" + count({"waypoints_total"}) + " waypoints, " + count({"identification", "iterations"}) + " moves";
    } else if (const auto res = scenarios::read_result(out, r); res.present && !res.stderr_tail.empty()) {
      what += ": " + res.stderr_tail.back();
    }
    // Time left: the runs not started and those running, each at the mean time its scenario's
    // runs took here (in any group), or the mean of all runs so far for a scenario not yet seen
    // (Table II's runs differ tenfold: a letter takes seconds, the brushing pattern a minute).
    by_stem[r.stem].first += seconds;
    by_stem[r.stem].second += 1;
    const double mean = busy / static_cast<double>(done);
    auto expected = [&](int i) {
      const auto s = by_stem.find(sw.runs[static_cast<std::size_t>(i)].stem);
      return s == by_stem.end() ? mean : s->second.first / s->second.second;
    };
    double left = 0;
    for (std::size_t k = next; k < todo.size(); ++k) left += expected(todo[k]);
    for (const auto& [p, i] : running) left += std::max(0.0, expected(i) - (now() - started[i]));
    std::fprintf(stderr, "[%zu/%zu] %s: %s, %.0f s; about %.1f min left\n", done, todo.size(), r.id.c_str(), what.c_str(), seconds,
                 left / o.jobs / 60);
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  for (std::size_t i = next; i < todo.size(); ++i) status[todo[i]] = "not run";
  for (auto& [i, st] : status)
    if (st == "pending") st = "not run";  // stopped before its run started
  write_manifest(sw, out, status, {{"backend", "local"}, {"command", command}});
  if (g_signals > 0) {
    std::fprintf(stderr, "sweep: stopped by %s: %zu of %zu runs to do ended this time; %s/manifest.json says which\n",
                 g_last_signal == SIGINT ? "SIGINT" : "SIGTERM", done, todo.size(), out.c_str());
    return 128 + g_last_signal;
  }
  report_now(out, "ijpf report " + out);
  std::printf("%s\n", nlohmann::json{{"runs", sw.runs.size()}, {"ran", done}, {"skipped", skipped}, {"failed", failed}, {"out", out}}
                          .dump()
                          .c_str());
  return failed ? 1 : 0;
}

// "0,2,5-9": the indices of the runs the array covers.
std::string index_list(const std::vector<int>& idx) {
  std::string s;
  for (std::size_t i = 0; i < idx.size();) {
    std::size_t j = i;
    while (j + 1 < idx.size() && idx[j + 1] == idx[j] + 1) ++j;
    s += (s.empty() ? "" : ",") + std::to_string(idx[i]) + (j > i ? "-" + std::to_string(idx[j]) : "");
    i = j + 1;
  }
  return s;
}

// sbatch with arguments; its stdout (the job id, with --parsable) or an error with its stderr.
std::string sbatch(const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> a = {"/usr/bin/env", "sbatch"};
  a.insert(a.end(), args.begin(), args.end());
  const pid_t pid = spawn_logged(a, log, "sweep");
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0)
    if (errno != EINTR) throw std::runtime_error(std::string("sweep: waitpid: ") + std::strerror(errno));
  std::ifstream in(log);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
  const int code = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
  if (code == 127) throw std::invalid_argument("sweep --backend slurm: sbatch not found on PATH (is this a Slurm login node?)");
  if (code != 0) throw std::runtime_error("sweep: sbatch exited " + std::to_string(code) + ": " + filter::one_line(text));
  return text;
}

int sweep_slurm(const Options& o, const std::string& command) {
  std::string out;
  const Sweep sw = load(o, &out);
  std::vector<int> todo;
  std::map<int, std::string> status;
  for (const SweepRun& r : sw.runs) {
    status[r.index] = fs::exists(out) ? status_of(out, r) : "pending";
    if (status[r.index] != "complete") todo.push_back(r.index);
  }
  const std::string ijpf = o.ijpf.empty() ? self_path() : o.ijpf;
  const std::string slurm = out + "/slurm";
  std::ostringstream array;
  array << "#!/bin/bash\n"
        << "# ijpf sweep " << sw.name << ": one run per array task, the task's index into " << out << "/manifest.json.\n"
        << "# The nodes need only the shared filesystem holding " << out << " and the ijpf binary.\n"
        << "#SBATCH --job-name=ijpf-" << sw.name << "\n"
        << "#SBATCH --array=" << index_list(todo) << (o.max_parallel > 0 ? "%" + std::to_string(o.max_parallel) : "") << "\n"
        << "#SBATCH --output=" << slurm << "/logs/%A_%a.out\n"
        << "#SBATCH --chdir=" << fs::current_path().string() << "\n"
        << "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n";
  if (!o.partition.empty()) array << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time_limit.empty()) array << "#SBATCH --time=" << o.time_limit << "\n";
  if (!o.mem.empty()) array << "#SBATCH --mem=" << o.mem << "\n";
  for (const auto& a : o.sbatch_args) array << "#SBATCH " << a << "\n";
  array << "exec " << quote(ijpf) << " sweep-task " << quote(out) << " \"$SLURM_ARRAY_TASK_ID\"\n";
  std::ostringstream report;
  report << "#!/bin/bash\n"
         << "# ijpf sweep " << sw.name << ": the report, once the array has ended (--dependency on the command line).\n"
         << "#SBATCH --job-name=ijpf-" << sw.name << "-report\n"
         << "#SBATCH --output=" << slurm << "/logs/report_%j.out\n"
         << "#SBATCH --chdir=" << fs::current_path().string() << "\n"
         << "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n";
  if (!o.partition.empty()) report << "#SBATCH --partition=" << o.partition << "\n";
  if (!o.time_limit.empty()) report << "#SBATCH --time=" << o.time_limit << "\n";
  for (const auto& a : o.sbatch_args) report << "#SBATCH " << a << "\n";
  report << "exec " << quote(ijpf) << " report " << quote(out) << "\n";
  if (o.dry_run) {
    std::printf("# %s/slurm/array.sbatch (%zu of %zu runs)\n%s\n# %s/slurm/report.sbatch, submitted with --dependency=%s:<the array's job id>\n%s",
                out.c_str(), todo.size(), sw.runs.size(), array.str().c_str(), out.c_str(), o.dependency.c_str(), report.str().c_str());
    std::fprintf(stderr, "sweep --dry-run: nothing written, nothing submitted\n");
    return 0;
  }
  fs::create_directories(slurm + "/logs");
  SweepLock lock(out);
  if (todo.empty()) {
    write_manifest(sw, out, status, {{"backend", "slurm"}, {"command", command}});
    std::fprintf(stderr, "sweep %s: all %zu runs complete already; nothing submitted\n", sw.name.c_str(), sw.runs.size());
    return report_now(out, "ijpf report " + out);
  }
  filter::write_file_atomically(slurm + "/array.sbatch", array.str());
  filter::write_file_atomically(slurm + "/report.sbatch", report.str());
  write_manifest(sw, out, status, {{"backend", "slurm"}, {"command", command}});
  const std::string array_id = sbatch({"--parsable", slurm + "/array.sbatch"}, slurm + "/sbatch-array.txt");
  const std::string job = array_id.substr(0, array_id.find(';'));
  std::fprintf(stderr, "sweep %s: job array %s submitted: %zu runs (%zu complete already)%s\n", sw.name.c_str(), job.c_str(), todo.size(),
               sw.runs.size() - todo.size(), o.max_parallel > 0 ? (", at most " + std::to_string(o.max_parallel) + " at once").c_str() : "");
  std::vector<std::string> rep = {"--parsable", "--dependency=" + o.dependency + ":" + job};
  if (o.wait) rep.push_back("--wait");
  rep.push_back(slurm + "/report.sbatch");
  write_manifest(sw, out, status, {{"backend", "slurm"}, {"command", command}, {"slurm", {{"array_job", job}}}});
  if (o.wait) std::fprintf(stderr, "sweep %s: waiting for the array and the report job\n", sw.name.c_str());
  std::string report_id;
  try {
    report_id = sbatch(rep, slurm + "/sbatch-report.txt");
  } catch (const std::runtime_error& e) {
    if (!o.wait) throw;
    // With --wait sbatch exits as the job did: the report itself says what went wrong.
    std::fprintf(stderr, "%s\n", e.what());
    return 1;
  }
  report_id = report_id.substr(0, report_id.find(';'));
  write_manifest(sw, out, status, {{"backend", "slurm"}, {"command", command}, {"slurm", {{"array_job", job}, {"report_job", report_id}}}});
  std::printf("%s\n", nlohmann::json{{"runs", sw.runs.size()}, {"submitted", todo.size()}, {"array_job", job}, {"report_job", report_id},
                                     {"out", out}}
                          .dump()
                          .c_str());
  return 0;
}

int sweep_task(const std::string& out, const std::string& index_text, bool forward) {
  const Sweep sw = scenarios::read_manifest(out + "/manifest.json");
  std::size_t used = 0;
  long index = -1;
  try {
    index = std::stol(index_text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != index_text.size() || index < 0 || index >= static_cast<long>(sw.runs.size()))
    throw std::invalid_argument("sweep-task: index '" + index_text + "': expected 0 to " + std::to_string(sw.runs.size() - 1) + " (" +
                                out + "/manifest.json lists " + std::to_string(sw.runs.size()) + " runs)");
  // A local sweep prints each run's end itself; under Slurm this goes to the task's log.
  return scenarios::run_sweep_task(self_path(), out, sw.runs[static_cast<std::size_t>(index)], forward, forward ? nullptr : stderr);
}

std::string command_line(CLI::App* c, const std::string& head) {
  std::string command = head;
  for (const auto& opt : c->get_options()) {
    if (opt->count() == 0) continue;
    if (opt->get_lnames().empty()) {
      for (const auto& v : opt->results()) command += " " + v;
    } else if (opt->get_expected_min() == 0) {
      command += " --" + opt->get_lnames()[0];
    } else {
      for (const auto& v : opt->results()) command += " --" + opt->get_lnames()[0] + " " + v;
    }
  }
  return command;
}

}  // namespace

void add_sweep(CLI::App& app, Run* run) {
  CLI::App* c = app.add_subcommand("sweep", "Run a sweep (scenarios x seeds x overrides) here or as a Slurm job array, then its report");
  auto o = std::make_shared<Options>();
  c->add_option("sweep", o->file, "Sweep file (YAML; docs/sweeps.md)")->required();
  c->add_option("--out", o->out, "The sweep's folder (default runs/<name>/): manifest.json, <group>/<scenario>-<seed>/, report.md");
  c->add_option("--backend", o->backend, "local: runs here, --jobs at a time; slurm: a job array and a report job")
      ->check(CLI::IsMember({"local", "slurm"}))->capture_default_str();
  c->add_option("--jobs", o->jobs, "--backend local: runs at once")->check(CLI::Range(1, 256))->capture_default_str();
  c->add_flag("--dry-run", o->dry_run, "--backend slurm: print the sbatch scripts; write and submit nothing");
  c->add_option("--partition", o->partition, "--backend slurm: sbatch --partition");
  c->add_option("--time", o->time_limit, "--backend slurm: sbatch --time, per run (e.g. 00:20:00)");
  c->add_option("--mem", o->mem, "--backend slurm: sbatch --mem, per run (e.g. 2G)");
  c->add_option("--max-parallel", o->max_parallel, "--backend slurm: at most this many runs at once (the array's %M)")->check(CLI::Range(1, 100000));
  c->add_option("--sbatch-arg", o->sbatch_args, "--backend slurm: a further #SBATCH line for both jobs (e.g. --account=lab), repeatable");
  c->add_option("--ijpf", o->ijpf, "--backend slurm: the ijpf binary as the nodes see it (default: this one)");
  c->add_option("--dependency", o->dependency, "--backend slurm: when the report job runs: afterany (every run ended) or afterok")
      ->check(CLI::IsMember({"afterany", "afterok"}))->capture_default_str();
  c->add_flag("--wait", o->wait, "--backend slurm: return once the report job has ended (sbatch --wait)");
  c->callback([run, o, c] {
    const std::string command = command_line(c, "ijpf sweep");
    *run = [o, command] {
      try {
        if (o->backend == "slurm") return sweep_slurm(*o, command);
        if (o->dry_run) throw std::invalid_argument("--dry-run: only with --backend slurm (a local sweep's runs are listed in its manifest)");
        return sweep_local(*o, command);
      } catch (const ScenarioError& e) {
        throw std::invalid_argument(e.what());
      }
    };
  });

  CLI::App* t = app.add_subcommand("sweep-task", "One run of a sweep by its index (what each Slurm array task runs)");
  auto out = std::make_shared<std::string>();
  auto index = std::make_shared<std::string>();
  auto forward = std::make_shared<bool>(false);
  t->add_option("out", *out, "The sweep's folder (holding manifest.json)")->required();
  t->add_option("index", *index, "The run's index in the manifest ($SLURM_ARRAY_TASK_ID)")->required();
  t->add_flag("--forward-signals", *forward, "Pass SIGINT and SIGTERM on to the run (a local sweep's workers)");
  t->callback([run, out, index, forward] {
    *run = [out, index, forward] {
      try {
        return sweep_task(*out, *index, *forward);
      } catch (const ScenarioError& e) {
        throw std::invalid_argument(e.what());
      }
    };
  });

  CLI::App* r = app.add_subcommand("report", "Tables and plots of a sweep's runs or of any folder of runs (report.md, report.csv, runs.csv)");
  auto dir = std::make_shared<std::string>();
  r->add_option("dir", *dir, "A sweep's folder, or any folder with runs (metrics.json) below it")->required();
  r->callback([run, dir, r] {
    const std::string command = command_line(r, "ijpf report");
    *run = [dir, command] {
      try {
        const scenarios::ReportFiles f = scenarios::write_report(*dir, command);
        std::printf("%s\n", nlohmann::json{{"runs", f.runs}, {"completed", f.completed}, {"incomplete", f.incomplete}, {"failed", f.failed},
                                           {"not_run", f.not_run}, {"report", f.markdown}, {"csv", f.csv}, {"runs_csv", f.runs_csv},
                                           {"plots", f.plots}}
                                .dump()
                                .c_str());
        return 0;
      } catch (const ScenarioError& e) {
        throw std::invalid_argument(e.what());
      }
    };
  });
}

}  // namespace ijpf::cli
