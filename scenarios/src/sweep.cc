#include "ijpf/scenarios/sweep.h"

#include <glob.h>
#include <pthread.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstring>
#include <ctime>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "ijpf/filter/io.h"
#include "ijpf/scenarios/process.h"
#include "ijpf/scenarios/scenario.h"
#include "yaml_reader.h"

namespace ijpf::scenarios {
namespace {

namespace fs = std::filesystem;

// The files a pattern matches (sorted): relative to the sweep file's folder, else to the
// repository's; an absolute one as it is.
std::vector<std::string> match(const std::string& pattern, const fs::path& base) {
  auto run = [](const std::string& p) {
    std::vector<std::string> out;
    glob_t g{};
    if (::glob(p.c_str(), GLOB_ERR, nullptr, &g) == 0)
      for (std::size_t i = 0; i < g.gl_pathc; ++i) out.push_back(g.gl_pathv[i]);
    ::globfree(&g);
    std::vector<std::string> files;
    for (const auto& f : out)
      if (fs::is_regular_file(f)) files.push_back(fs::weakly_canonical(f).string());
    return files;
  };
  if (fs::path(pattern).is_absolute()) return run(pattern);
  std::vector<std::string> here = run((base / pattern).string());
  if (!here.empty()) return here;
  return run((fs::path(repository_root()) / pattern).string());
}

// A scalar as --set takes it: the text as written in the sweep file.
std::string scalar(const Reader& r, const YAML::Node& n, const std::string& key) {
  if (!n.IsScalar()) r.fail(key, "expected a value (a number, true/false or text); got " + describe(n));
  return n.Scalar();
}

// A key of a scenario (dots between sections): checked as a name here; whether the scenario
// has it is checked by loading each scenario with it.
std::string scenario_key(const Reader& r, const YAML::Node& k, const std::string& where) {
  if (!k.IsScalar() || k.Scalar().empty()) r.fail(where, "a key must be a scenario key such as filter.particles; got " + describe(k));
  return k.Scalar();
}

// A group's folder name: what a file system takes, the same for the same settings.
std::string folder_name(const std::string& group) {
  std::string f = group;
  for (char& c : f)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || std::strchr("._=,+-", c))) c = '_';
  if (f.empty() || f[0] == '.' || f[0] == '-') f = "_" + f;
  return f;
}

std::string now_iso() {
  char b[32];
  const std::time_t t = std::time(nullptr);
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return b;
}

std::atomic<int> g_task_signal{0};
std::atomic<int> g_task_signals{0};
extern "C" void on_task_signal(int sig) {
  g_task_signal = sig;
  ++g_task_signals;
}

}  // namespace

std::vector<std::uint64_t> parse_seeds(const std::string& text, const std::string& what) {
  std::vector<std::uint64_t> seeds;
  std::stringstream in(text);
  std::string part;
  auto number = [&](const std::string& s) {
    std::size_t used = 0;
    unsigned long long v = 0;
    try {
      v = std::stoull(s, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != s.size() || s.empty() || s[0] == '-' || s[0] == '+' || s[0] == ' ')
      throw std::invalid_argument(what + ": '" + text + "': expected N, N-M or a list N,M,...");
    return static_cast<std::uint64_t>(v);
  };
  while (std::getline(in, part, ',')) {
    const std::size_t dash = part.find('-', 1);
    if (dash == std::string::npos) {
      seeds.push_back(number(part));
    } else {
      const std::uint64_t a = number(part.substr(0, dash)), b = number(part.substr(dash + 1));
      if (b < a || b - a > 100000) throw std::invalid_argument(what + ": '" + part + "': expected a range low-high");
      for (std::uint64_t s = a; s <= b; ++s) seeds.push_back(s);
    }
  }
  if (seeds.empty()) throw std::invalid_argument(what + ": none given");
  return seeds;
}

Sweep load_sweep(const std::string& file, const std::string& out) {
  YAML::Node root = load_yaml(file, "sweep file");
  const Reader r{file};
  if (!root.IsMap()) r.fail("(top level)", "a sweep file is a map of keys (name, scenarios, seeds, variants, grid, set, video, run_args)");
  Sweep sw;
  sw.file = file;
  std::vector<std::string> patterns;
  std::vector<std::uint64_t> seeds;
  bool have_seeds = false;
  std::vector<std::pair<std::string, std::vector<std::pair<std::string, std::string>>>> variants;
  std::vector<std::pair<std::string, std::vector<std::string>>> grid;
  std::vector<std::pair<std::string, std::string>> fixed;
  bool video = false;
  std::vector<std::string> run_args;
  section(r, root, "", {
      {"name", [&](auto& n, auto& k) { sw.name = r.text(n, k); }},
      {"scenarios", [&](auto& n, auto& k) {
         if (n.IsScalar()) patterns.push_back(n.Scalar());
         else if (n.IsSequence())
           for (std::size_t i = 0; i < n.size(); ++i) patterns.push_back(r.text(n[i], k + "[" + std::to_string(i) + "]"));
         else r.fail(k, "expected a file, a glob or a list of them; got " + describe(n));
       }},
      {"seeds", [&](auto& n, auto& k) {
         have_seeds = true;
         try {
           if (n.IsScalar()) {
             seeds = parse_seeds(n.Scalar(), k);
           } else if (n.IsSequence()) {
             for (std::size_t i = 0; i < n.size(); ++i) {
               const std::string item = k + "[" + std::to_string(i) + "]";
               const std::vector<std::uint64_t> s = parse_seeds(r.text(n[i], item), item);
               seeds.insert(seeds.end(), s.begin(), s.end());
             }
           } else {
             r.fail(k, "expected N, N-M or a list; got " + describe(n));
           }
         } catch (const std::invalid_argument& e) {
           throw ScenarioError(file + ": " + e.what());
         }
       }},
      {"variants", [&](auto& n, auto& k) {
         if (!n.IsMap()) r.fail(k, "expected a map of named sets of overrides (paper: {control.tolerance_mm: 1}); got " + describe(n));
         std::set<std::string> seen;
         for (const auto& v : n) {
           if (!v.first.IsScalar() || v.first.Scalar().empty()) r.fail(k, "a variant's name must be text; got " + describe(v.first));
           const std::string name = v.first.Scalar();
           const std::string vk = k + "." + name;
           if (!seen.insert(name).second) r.fail(vk, "given twice");
           std::vector<std::pair<std::string, std::string>> sets;
           if (v.second.IsMap()) {
             std::set<std::string> keys;
             for (const auto& kv : v.second) {
               const std::string key = scenario_key(r, kv.first, vk);
               if (!keys.insert(key).second) r.fail(vk + "." + key, "given twice");
               sets.push_back({key, scalar(r, kv.second, vk + "." + key)});
             }
           } else if (!(v.second.IsNull() || !v.second.IsDefined())) {
             r.fail(vk, "expected a map of scenario keys to values ({} for none); got " + describe(v.second));
           }
           variants.push_back({name, sets});
         }
         if (variants.empty()) r.fail(k, "empty: name at least one variant, or leave the key out");
       }},
      {"grid", [&](auto& n, auto& k) {
         if (!n.IsMap()) r.fail(k, "expected a map of scenario keys to lists of values; got " + describe(n));
         std::set<std::string> keys;
         for (const auto& kv : n) {
           const std::string key = scenario_key(r, kv.first, k);
           const std::string gk = k + "." + key;
           if (!keys.insert(key).second) r.fail(gk, "given twice");
           std::vector<std::string> values;
           if (kv.second.IsSequence()) {
             for (std::size_t i = 0; i < kv.second.size(); ++i) values.push_back(scalar(r, kv.second[i], gk + "[" + std::to_string(i) + "]"));
           } else {
             values.push_back(scalar(r, kv.second, gk));
           }
           if (values.empty()) r.fail(gk, "an empty list of values");
           grid.push_back({key, values});
         }
       }},
      {"set", [&](auto& n, auto& k) {
         if (!n.IsMap()) r.fail(k, "expected a map of scenario keys to values; got " + describe(n));
         std::set<std::string> keys;
         for (const auto& kv : n) {
           const std::string key = scenario_key(r, kv.first, k);
           if (!keys.insert(key).second) r.fail(k + "." + key, "given twice");
           fixed.push_back({key, scalar(r, kv.second, k + "." + key)});
         }
       }},
      {"video", [&](auto& n, auto& k) { video = r.boolean(n, k); }},
      {"run_args", [&](auto& n, auto& k) {
         if (!n.IsSequence()) r.fail(k, "expected a list of `ijpf run` options, e.g. [--hal, dynamixel]; got " + describe(n));
         for (std::size_t i = 0; i < n.size(); ++i) {
           const std::string a = r.text(n[i], k + "[" + std::to_string(i) + "]");
           for (const char* own : {"--out", "--seed", "--set", "--no-video", "--quiet"})
             if (a == own || a.rfind(std::string(own) + "=", 0) == 0)
               r.fail(k, std::string(own) + " is the sweep's own (use seeds, set, grid, video)");
           run_args.push_back(a);
         }
       }},
  });
  if (sw.name.empty()) r.fail("name", "missing: the sweep's name (its folder is runs/<name>/ by default)");
  if (sw.name.size() > 100 || sw.name[0] == '.' || sw.name[0] == '-' ||
      sw.name.find_first_not_of("ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789._-") != std::string::npos)
    r.fail("name", "letters, digits, '.', '_' and '-' only, at most 100, not first '.' or '-' (it names the folder); got '" + sw.name + "'");
  if (patterns.empty()) r.fail("scenarios", "missing or empty: scenario files or globs (scenarios/icra_*.yaml)");
  if (!have_seeds) r.fail("seeds", "missing: N, N-M or a list (101-110 are held out: report on them, never tune on them)");
  if (seeds.empty()) r.fail("seeds", "an empty list");
  sw.out = out.empty() ? "runs/" + sw.name : out;
  if (fs::exists(sw.out) && !fs::is_directory(sw.out)) throw ScenarioError("--out " + sw.out + ": exists and is not a folder");
  sw.out = fs::absolute(sw.out).lexically_normal().string();
  while (sw.out.size() > 1 && sw.out.back() == '/') sw.out.pop_back();

  // The scenario files, in the order the patterns name them, each once.
  const fs::path base = fs::absolute(file).parent_path();
  std::vector<std::string> files;
  std::map<std::string, std::string> by_stem;
  for (const auto& p : patterns) {
    const std::vector<std::string> m = match(p, base);
    if (m.empty())
      r.fail("scenarios", "'" + p + "' matches no file (looked in " + base.string() + " and " + repository_root() + ")");
    for (const auto& f : m) {
      if (std::find(files.begin(), files.end(), f) != files.end()) continue;
      const std::string stem = fs::path(f).stem().string();
      if (auto it = by_stem.find(stem); it != by_stem.end())
        r.fail("scenarios", "two files named " + stem + ": " + it->second + " and " + f + " (run folders are named by the file's name)");
      by_stem[stem] = f;
      files.push_back(f);
    }
  }

  // Variants x grid points: each a group of overrides.
  struct Point {
    std::string group;
    std::vector<std::pair<std::string, std::string>> sets;
    std::string where;  // for messages: which variant and grid values
  };
  std::vector<Point> points;
  if (variants.empty()) variants.push_back({"", {}});
  for (const auto& [vname, vsets] : variants) {
    std::vector<std::size_t> at(grid.size(), 0);
    for (;;) {
      Point pt;
      pt.sets = vsets;
      std::string g = vname;
      pt.where = vname.empty() ? "" : "variants." + vname;
      for (std::size_t i = 0; i < grid.size(); ++i) {
        const auto& [key, values] = grid[i];
        pt.sets.push_back({key, values[at[i]]});
        g += (g.empty() ? "" : ",") + key + "=" + values[at[i]];
        pt.where += (pt.where.empty() ? "" : ", ") + std::string("grid.") + key + "=" + values[at[i]];
      }
      for (const auto& f : fixed) {
        pt.sets.push_back(f);
        if (pt.where.empty()) pt.where = "set";
      }
      pt.group = g.empty() ? "runs" : g;
      points.push_back(pt);
      std::size_t i = grid.size();
      while (i > 0 && ++at[i - 1] == grid[i - 1].second.size()) at[--i] = 0;
      if (i == 0) break;
    }
  }
  std::map<std::string, std::string> folders;
  for (const auto& pt : points) {
    const std::string f = folder_name(pt.group);
    if (auto it = folders.find(f); it != folders.end() && it->second != pt.group)
      r.fail("variants", "'" + it->second + "' and '" + pt.group + "' would share the folder " + f);
    folders[f] = pt.group;
  }

  // Every run, each scenario loaded with its overrides: an unknown key or a bad value here, not
  // on a cluster node an hour later.
  for (const auto& pt : points) {
    std::vector<std::string> sets;
    for (const auto& [k, v] : pt.sets) sets.push_back(k + "=" + v);
    for (const auto& f : files) {
      try {
        load_scenario(f, sets);
      } catch (const ScenarioError& e) {
        throw ScenarioError(file + ": " + (pt.where.empty() ? std::string("scenarios") : pt.where) + ": " + e.what());
      }
      const std::string yaml = resolved_scenario_yaml(f, sets);
      const std::string stem = fs::path(f).stem().string();
      for (std::uint64_t seed : seeds) {
        SweepRun run;
        run.index = static_cast<int>(sw.runs.size());
        run.group = pt.group;
        run.id = folder_name(pt.group) + "/" + stem + "-" + std::to_string(seed);
        run.scenario = f;
        run.stem = stem;
        run.seed = seed;
        run.overrides = pt.sets;
        run.args = {f, "--seed", std::to_string(seed), "--out", (fs::path(sw.out) / run.id).string(), "--quiet"};
        if (!video) run.args.push_back("--no-video");
        for (const auto& s : sets) run.args.insert(run.args.end(), {"--set", s});
        run.args.insert(run.args.end(), run_args.begin(), run_args.end());
        run.settings = {{"scenario", yaml}, {"seed", seed}, {"video", video}, {"run_args", run_args}};
        sw.runs.push_back(std::move(run));
      }
    }
  }
  return sw;
}

nlohmann::json sweep_manifest(const Sweep& sweep) {
  nlohmann::json m = {{"sweep", fs::weakly_canonical(sweep.file).string()},
                      {"name", sweep.name},
                      {"out", sweep.out},
                      {"written", now_iso()},
                      {"runs", nlohmann::json::array()}};
  for (const SweepRun& r : sweep.runs) {
    nlohmann::json o = nlohmann::json::object();
    for (const auto& [k, v] : r.overrides) o[k] = v;
    m["runs"].push_back({{"index", r.index}, {"id", r.id}, {"group", r.group}, {"scenario", r.scenario}, {"stem", r.stem},
                         {"seed", r.seed}, {"overrides", o}, {"args", r.args}, {"settings", r.settings}, {"status", "pending"}});
  }
  return m;
}

Sweep read_manifest(const std::string& manifest_file) {
  const nlohmann::json m = read_json_file(manifest_file);
  auto bad = [&](const std::string& why) { return ScenarioError(manifest_file + ": not a sweep manifest (" + why + ")"); };
  if (!m.is_object()) throw bad("missing or not JSON");
  if (!m.contains("runs") || !m["runs"].is_array()) throw bad("no runs");
  Sweep sw;
  sw.file = m.value("sweep", "");
  sw.name = m.value("name", "");
  sw.out = fs::absolute(fs::path(manifest_file).parent_path()).lexically_normal().string();
  try {
    for (const auto& j : m["runs"]) {
      SweepRun r;
      r.index = j.at("index").get<int>();
      r.id = j.at("id").get<std::string>();
      r.group = j.at("group").get<std::string>();
      r.scenario = j.at("scenario").get<std::string>();
      r.stem = j.at("stem").get<std::string>();
      r.seed = j.at("seed").get<std::uint64_t>();
      for (const auto& [k, v] : j.at("overrides").items()) r.overrides.push_back({k, v.get<std::string>()});
      r.args = j.at("args").get<std::vector<std::string>>();
      r.settings = j.at("settings");
      if (r.index != static_cast<int>(sw.runs.size())) throw bad("run " + std::to_string(sw.runs.size()) + " has index " + std::to_string(r.index));
      if (r.id.find("..") != std::string::npos || r.id.empty() || r.id[0] == '/') throw bad("run id '" + r.id + "' leaves the sweep's folder");
      sw.runs.push_back(std::move(r));
    }
  } catch (const nlohmann::json::exception& e) {
    throw bad(e.what());
  }
  return sw;
}

RunResult read_result(const std::string& out, const SweepRun& run) {
  RunResult res;
  const nlohmann::json j = read_json_file((fs::path(out) / (run.id + ".result.json")).string());
  if (!j.is_object() || !j.contains("exit_code") || !j["exit_code"].is_number_integer()) return res;
  res.present = true;
  res.exit_code = j["exit_code"].get<int>();
  res.seconds = j.value("seconds", 0.0);
  if (j.contains("stderr_tail") && j["stderr_tail"].is_array())
    for (const auto& l : j["stderr_tail"])
      if (l.is_string()) res.stderr_tail.push_back(l.get<std::string>());
  if (j.contains("settings")) res.settings = j["settings"];
  return res;
}

bool run_complete(const std::string& out, const SweepRun& run) {
  const RunResult res = read_result(out, run);
  if (!res.present || (res.exit_code != 0 && res.exit_code != 1) || res.settings != run.settings) return false;
  const nlohmann::json m = read_json_file((fs::path(out) / run.id / "metrics.json").string());
  return m.is_object() && m.contains("wall_time_s");
}

int run_sweep_task(const std::string& program, const std::string& out, const SweepRun& run, bool forward_signals,
                   std::FILE* log) {
  if (run_complete(out, run)) {
    if (log) std::fprintf(log, "sweep: %s: complete for these settings, skipped\n", run.id.c_str());
    return 0;
  }
  const fs::path dir = fs::path(out) / run.id;
  const std::string log_file = dir.string() + ".log", result_file = dir.string() + ".result.json";
  fs::remove(result_file);
  fs::remove_all(dir);
  fs::create_directories(dir.parent_path());
  // Signals: caught, so that this process outlives its run and records how it ended. A local
  // sweep starts this process with them blocked: one sent while it started up is delivered here.
  struct sigaction sa{}, old_int{}, old_term{};
  sa.sa_handler = on_task_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // waitpid returns EINTR, and the loop passes the signal on
  g_task_signals = 0;
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);
  sigset_t stops;
  sigemptyset(&stops);
  sigaddset(&stops, SIGINT);
  sigaddset(&stops, SIGTERM);
  pthread_sigmask(SIG_UNBLOCK, &stops, nullptr);
  if (g_task_signals > 0) {
    // Stopped before the run started: nothing ran, nothing to record (the run stays to do).
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    if (log) std::fprintf(log, "sweep: %s: stopped before it started\n", run.id.c_str());
    return 128 + g_task_signal;
  }
  std::vector<std::string> args = {program, "run"};
  args.insert(args.end(), run.args.begin(), run.args.end());
  const auto t0 = std::chrono::steady_clock::now();
  // The run starts with the stop signals blocked and unblocks them once its handlers are in
  // place (hal::install_stop_signals): a stop passed on while it loads is not fatal to it.
  const pid_t pid = spawn(args, Spawn{log_file, false, true}, "sweep " + run.id);
  int status = 0, passed_on = 0;
  // Polled rather than a blocking waitpid, so that a signal landing anywhere (also just before the
  // wait would begin, where it would interrupt nothing) is passed on within 20 ms.
  for (;;) {
    if (forward_signals)
      for (; passed_on < g_task_signals; ++passed_on) ::kill(pid, g_task_signal);
    const pid_t w = ::waitpid(pid, &status, WNOHANG);
    if (w == pid) break;
    if (w < 0 && errno != EINTR) throw std::runtime_error("sweep " + run.id + ": waitpid: " + std::strerror(errno));
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  // The log's last lines: why a run failed, without opening its log.
  std::deque<std::string> tail;
  {
    std::ifstream in(log_file);
    std::string line;
    while (std::getline(in, line)) {
      if (line.size() > 500) line = line.substr(0, 500) + "...";
      tail.push_back(line);
      if (tail.size() > 10) tail.pop_front();
    }
  }
  char host[256] = "";
  ::gethostname(host, sizeof host - 1);
  const nlohmann::json res = {{"id", run.id},
                              {"index", run.index},
                              {"exit_code", code},
                              {"seconds", std::round(seconds * 1000) / 1000},
                              {"finished", now_iso()},
                              {"host", host},
                              {"stderr_tail", std::vector<std::string>(tail.begin(), tail.end())},
                              {"settings", run.settings}};
  filter::write_file_atomically(result_file, res.dump(2) + "\n");
  if (log)
    std::fprintf(log, "sweep: %s: exit %d after %.1f s%s\n", run.id.c_str(), code, seconds,
                 code == 0 || code == 1 ? "" : (" (see " + log_file + ")").c_str());
  return code;
}

}  // namespace ijpf::scenarios
