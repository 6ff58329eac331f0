// Sweeps and reports on the twin (issue 17), through the `ijpf` binary as a user runs them. The
// runs are the letter I at the paper's 1 mm tolerance and 0.5 mm spacing, a few seconds each.
// Label sweep.
#include <cctype>

#include "sweep_fixture.h"

namespace {

using namespace sweep_test;

// --- Local sweeps on the twin.

TEST_F(Sweep, ALocalSweepRunsEachRunOnceReportsThemAndResumesOnlyWhatIsMissing) {
  const std::string f = six_runs();
  const fs::path out = dir_ / "out";
  Result r = ijpf("sweep " + f + " --jobs 2 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  nlohmann::json summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["runs"], 6);
  EXPECT_EQ(summary["ran"], 6);
  EXPECT_EQ(summary["skipped"], 0);
  const nlohmann::json manifest = read_json(out / "manifest.json");
  std::map<std::string, nlohmann::json> first;
  for (const auto& run : manifest["runs"]) {
    EXPECT_EQ(run["status"], "complete") << run["id"];
    const nlohmann::json m = read_json(out / run["id"].get<std::string>() / "metrics.json");
    ASSERT_TRUE(m.is_object()) << run["id"];
    EXPECT_EQ(m["seed"], run["seed"]);
    EXPECT_EQ(m["waypoint_spacing_mm"], 0.5);  // the sweep's `set` reached the run
    EXPECT_EQ(std::to_string(m["identification"]["particles"].get<int>()), run["overrides"]["filter.particles"].get<std::string>());
    first[run["id"]] = m;
  }
  // The report's figures are the runs' own: its CSV against the mean, over the seeds that reached
  // every waypoint (the letter I at the paper's settings does not on every seed), taken here.
  std::ifstream csv(out / "report.csv");
  std::string header, line;
  std::getline(csv, header);
  std::vector<std::string> cols;
  std::istringstream hs(header);
  for (std::string c; std::getline(hs, c, ',');) cols.push_back(c);
  const auto col = [&](const std::string& name) { return std::find(cols.begin(), cols.end(), name) - cols.begin(); };
  const std::string md = slurp(out / "report.md");
  int lines = 0;
  while (std::getline(csv, line)) {
    std::vector<std::string> v;
    std::istringstream ls(line);
    for (std::string c; std::getline(ls, c, ',');) v.push_back(c);
    ASSERT_EQ(v.size(), cols.size()) << line;
    const std::string group = v[0];
    double sum = 0;
    int completed = 0;
    for (const auto& [id, m] : first)
      if (id.rfind(group + "/", 0) == 0 && m["stopped"].is_null() && m["waypoints_reached"] == m["waypoints_total"]) {
        sum += m["path_error_mm"]["mean"].get<double>();
        ++completed;
      }
    EXPECT_EQ(v[col("completed")], std::to_string(completed)) << group;
    EXPECT_EQ(v[col("runs")], "3") << group;
    if (completed > 0) {
      EXPECT_NEAR(std::stod(v[col("path_error_mm_mean")]), sum / completed, 1e-4) << group;
    }
    EXPECT_EQ(v[col("paper_x_mm")], "0.773");  // Table II's I
    EXPECT_NE(md.find("| " + group + " | icra-I (I) | " + std::to_string(completed) + "/3 |"), std::string::npos) << md;
    ++lines;
  }
  EXPECT_EQ(lines, 2);
  for (const char* png : {"moves.png", "path_error.png", "waypoint_error.png", "step_result_x.png"})
    EXPECT_GT(fs::file_size(out / "report" / png), 1000u) << png;

  // Resume: one run's folder gone, another's record gone; the four others are not touched.
  std::map<std::string, fs::file_time_type> mtimes;
  for (const auto& [id, m] : first) mtimes[id] = fs::last_write_time(out / id / "metrics.json");
  fs::remove_all(out / "filter.particles=1000/icra_i-2");
  fs::remove(out / "filter.particles=2000/icra_i-3.result.json");
  r = ijpf("sweep " + f + " --jobs 2 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["ran"], 2);
  EXPECT_EQ(summary["skipped"], 4);
  for (const auto& [id, m] : first) {
    const nlohmann::json again = read_json(out / id / "metrics.json");
    const bool rerun = id == "filter.particles=1000/icra_i-2" || id == "filter.particles=2000/icra_i-3";
    if (!rerun) {
      EXPECT_EQ(fs::last_write_time(out / id / "metrics.json"), mtimes[id]) << id << " was run again";
    }
    // The same seed and settings on the same machine: the same run.
    EXPECT_EQ(physics_only(again), physics_only(m)) << id;
  }
  // Other settings for the same folder (here the run options): those runs are run again.
  const std::string g = file("other.yaml", "name: six\nscenarios: [" IJPF_SOURCE_DIR "/scenarios/icra_i.yaml]\nseeds: 1\n"
                                           "grid: {filter.particles: [1000, 2000]}\n"
                                           "set: {control.tolerance_mm: 1, control.spacing_mm: 0.5}\nrun_args: [--hal, sim]\n");
  r = ijpf("sweep " + g + " --jobs 2 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["ran"], 2);
  EXPECT_EQ(summary["skipped"], 0);
}

TEST_F(Sweep, AFailingRunIsRecordedWithItsExitCodeAndTheOthersComplete) {
  // A scenario made to fail as it starts its path: a CSV path file that is not numbers.
  file("broken.csv", "x,y,z\nnot,a,number\n");
  const std::string broken = file("broken.yaml", "name: broken\nobject: " IJPF_SOURCE_DIR "/urdf/objects/blue_prism.urdf\n"
                                                 "path: {kind: csv, file: broken.csv}\n");
  const std::string f = file("fail.yaml", "name: fail\nscenarios: [" IJPF_SOURCE_DIR "/scenarios/icra_i.yaml, " + broken +
                                              "]\nseeds: [1, 2]\nset: {control.tolerance_mm: 1, control.spacing_mm: 0.5}\n");
  const fs::path out = dir_ / "out";
  const Result r = ijpf("sweep " + f + " --jobs 2 --out " + out.string());
  EXPECT_EQ(r.code, 1) << r.err;  // a run failed; the sweep went on
  const nlohmann::json summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["ran"], 4);
  EXPECT_EQ(summary["failed"], 2);
  const nlohmann::json manifest = read_json(out / "manifest.json");
  for (const auto& run : manifest["runs"]) {
    const std::string id = run["id"];
    if (run["stem"] == "icra_i") {
      EXPECT_EQ(run["status"], "complete") << id;
      EXPECT_TRUE(fs::exists(out / id / "metrics.json")) << id;
    } else {
      EXPECT_EQ(run["status"], "failed (exit 2)") << id;
      const nlohmann::json res = read_json(out / (id + ".result.json"));
      EXPECT_EQ(res["exit_code"], 2) << id;
      ASSERT_FALSE(res["stderr_tail"].empty()) << id;
      EXPECT_NE(res["stderr_tail"].back().get<std::string>().find("broken.csv"), std::string::npos) << res.dump();
    }
  }
  const std::string md = slurp(out / "report.md");
  EXPECT_NE(md.find("| runs | icra-I (I) | "), std::string::npos) << md;
  EXPECT_NE(md.find("| runs | broken | 0/2 |"), std::string::npos) << md;
  EXPECT_NE(md.find("- runs/broken-1: failed (exit 2, no metrics.json: "), std::string::npos) << md;
}

// `ijpf sweep FILE --jobs N --out OUT` in the background, from the repository, its stderr into
// `err`: the process to signal and reap (-1 if fork failed).
pid_t start_sweep(const std::string& file, const fs::path& out, int jobs, const std::string& err) {
  const pid_t pid = fork();
  if (pid == 0) {
    const std::string o = out.string(), n = std::to_string(jobs);
    ::chdir(IJPF_SOURCE_DIR);
    std::freopen(err.c_str(), "w", stderr);
    std::freopen("/dev/null", "w", stdout);
    ::execl(IJPF_BINARY, IJPF_BINARY, "sweep", file.c_str(), "--jobs", n.c_str(), "--out", o.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  return pid;
}

TEST_F(Sweep, CtrlCStopsTheRunningRunsCleanlyAndTheManifestSaysWhichFinished) {
  const std::string f = six_runs();
  const fs::path out = dir_ / "out";
  const std::string err = (dir_ / "stderr.txt").string();
  const pid_t pid = start_sweep(f, out, 1, err);
  ASSERT_GT(pid, 0);
  // Once the first run has ended and the second holds its folder's lock (so its stop signals are
  // in place, whatever the machine's load), Ctrl-C: SIGINT to the sweep.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  while (!fs::exists(out / "filter.particles=1000/icra_i-2/.ijpf-lock") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  EXPECT_TRUE(fs::exists(out / "filter.particles=1000/icra_i-1.result.json"));
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  ::kill(pid, SIGINT);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130) << slurp(err);
  const nlohmann::json manifest = read_json(out / "manifest.json");
  ASSERT_TRUE(manifest.is_object());
  EXPECT_EQ(manifest["runs"][0]["status"], "complete");
  // The run under way was stopped at its next step and wrote what it did.
  EXPECT_EQ(manifest["runs"][1]["status"], "stopped (exit 130)") << manifest["runs"][1].dump();
  const nlohmann::json stopped = read_json(out / "filter.particles=1000/icra_i-2/metrics.json");
  ASSERT_TRUE(stopped.is_object());
  EXPECT_EQ(stopped["stopped"], "SIGINT");
  for (std::size_t i = 2; i < 6; ++i) EXPECT_EQ(manifest["runs"][i]["status"], "not run") << i;
  EXPECT_NE(slurp(err).find("resume"), std::string::npos) << slurp(err);
  // Resumed: the one that finished is kept, the others run.
  const Result r = ijpf("sweep " + f + " --jobs 2 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["ran"], 5);
}


// The processes whose command line names `needle` (the sweep's folder): none may outlive a sweep.
std::vector<std::string> processes_naming(const std::string& needle) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.empty() || !std::isdigit(static_cast<unsigned char>(name[0]))) continue;
    std::string cmd = slurp(e.path() / "cmdline");
    std::replace(cmd.begin(), cmd.end(), '\0', ' ');
    if (cmd.find(needle) != std::string::npos) found.push_back(name + ": " + cmd);
  }
  return found;
}

TEST_F(Sweep, CtrlCWhileRunsAreStartingStopsEachCleanlyAndLeavesNoProcessBehind) {
  // Ctrl-C at the moment the first two runs are being started: each sweep task and each run is
  // then loading, before its own handlers are in place. The stop must be held until they are, not
  // kill them by the default action: a task stopped before its run began leaves it to do ("not
  // run"); a run that had begun stops at its first step and writes metrics.json saying so. And
  // no process is left behind.
  const std::string f = six_runs();
  const fs::path out = dir_ / "out";
  const std::string err = (dir_ / "stderr.txt").string();
  const pid_t pid = start_sweep(f, out, 2, err);
  ASSERT_GT(pid, 0);
  // The group folder appears when the first task starts, just before it starts its run.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::minutes(5);
  while (!fs::exists(out / "filter.particles=1000") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ::kill(pid, SIGINT);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 130) << slurp(err);
  EXPECT_EQ(processes_naming(out.string()), std::vector<std::string>{});
  const nlohmann::json manifest = read_json(out / "manifest.json");
  ASSERT_TRUE(manifest.is_object());
  for (std::size_t i = 0; i < 6; ++i) {
    const std::string st = manifest["runs"][i]["status"];
    const std::string id = manifest["runs"][i]["id"];
    if (i >= 2) {
      EXPECT_EQ(st, "not run") << i;
    } else if (st == "stopped (exit 130)") {
      const nlohmann::json m = read_json(out / id / "metrics.json");
      ASSERT_TRUE(m.is_object()) << id << ": stopped without writing metrics.json (killed while loading?)\n"
                                 << slurp(out / (id + ".log"));
      EXPECT_EQ(m["stopped"], "SIGINT") << id;
    } else {
      EXPECT_EQ(st, "not run") << id << ": " << manifest["runs"][i].dump();
    }
  }
  // Resumed: every run to do runs and completes.
  const Result r = ijpf("sweep " + f + " --jobs 2 --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["ran"], 6);
  EXPECT_EQ(nlohmann::json::parse(r.out)["failed"], 0);
}

}  // namespace
