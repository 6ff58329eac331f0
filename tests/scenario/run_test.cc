// A full scenario on the twin with its video (issue 5, acceptance 5; label scenario): the small
// heart of Table II with the blue prism, run by the `ijpf` binary as a user would, from the
// source tree. Every waypoint reached, metrics.json in the design doc's schema, path.csv and
// path.png written, and tracking.mp4 readable with one frame per control step.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <iterator>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/videoio.hpp>

namespace {

TEST(Scenario, SmallHeartEndToEndWithVideo) {
  const std::string out = ::testing::TempDir() + "ijpf_heart_small_" + std::to_string(getpid());
  const std::string cmd = "cd " IJPF_SOURCE_DIR " && " IJPF_BINARY " run scenarios/heart_small.yaml --quiet --out " + out;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(out + "/metrics.json");
  ASSERT_TRUE(in) << out;
  const nlohmann::json m = nlohmann::json::parse(in);
  for (const char* key : {"scenario", "seed", "hal", "identification", "stepwise_error_mm", "waypoint_error_mm",
                          "path_error_mm", "waypoint_spacing_mm", "waypoints_reached", "waypoints_total",
                          "control_steps", "wall_time_s", "sim_time_s", "tracking"})
    EXPECT_TRUE(m.contains(key)) << key;
  for (const char* axis : {"x", "y", "z"}) {
    EXPECT_TRUE(m["stepwise_error_mm"][axis].contains("mean"));
    EXPECT_TRUE(m["stepwise_error_mm"][axis].contains("std"));
    for (const char* reading : {"lag", "step_result"}) {
      EXPECT_TRUE(m["stepwise_error_mm"][reading][axis].contains("mean")) << reading;
      EXPECT_TRUE(m["stepwise_error_mm"][reading][axis].contains("std")) << reading;
    }
  }
  // The heart's 121 outline points are its defining points (section IV-D's segment ends).
  EXPECT_EQ(m["waypoint_error_mm"]["count"], 121);
  EXPECT_EQ(m["resampled_waypoint_error_mm"]["count"], m["waypoints_total"]);
  EXPECT_EQ(m["waypoints_reached_3d"].get<int>() + m["waypoints_reached_xy_only"].get<int>(),
            m["waypoints_reached"].get<int>());
  EXPECT_EQ(m["hal"], "sim");
  EXPECT_EQ(m["waypoints_reached"], m["waypoints_total"]);
  EXPECT_GT(m["waypoints_total"].get<int>(), 300);  // 17 mm round, at 0.05 mm spacing
  // On average within the scenario's waypoint tolerance (0.15 mm) of the goal path.
  EXPECT_LE(m["path_error_mm"]["mean"].get<double>(), 0.15);
  EXPECT_EQ(m["tracking"]["lost_frames"], 0);
  EXPECT_LE(m["tracking"]["pose_error_mm"]["max"].get<double>(), 0.3);
  for (const char* f : {"path.csv", "path.png", "tracking.mp4"})
    EXPECT_TRUE(std::filesystem::exists(out + "/" + f)) << f;
  cv::VideoCapture video(out + "/tracking.mp4");
  ASSERT_TRUE(video.isOpened());
  int frames = 0;
  cv::Mat frame;
  while (video.read(frame)) ++frames;
  EXPECT_EQ(frames, m["control_steps"].get<int>() + 1);
  std::filesystem::remove_all(out);
}


nlohmann::json read_json(const std::string& file) {
  std::ifstream in(file);
  EXPECT_TRUE(in) << file;
  return in ? nlohmann::json::parse(in) : nlohmann::json();
}

// A shipped scenario named by its absolute path runs from any working directory (its files are
// found from its folder, then the repository), and the same scenario and seed run twice give the
// same metrics.json, apart from the figures that time the machine (wall_time_s, filter_hz).
TEST(Scenario, RunsFromAnyFolderAndTheSameSeedGivesTheSameMetrics) {
  const std::string base = ::testing::TempDir() + "ijpf_repeat_" + std::to_string(getpid());
  nlohmann::json m[2];
  for (int i = 0; i < 2; ++i) {
    const std::string out = base + "_" + std::to_string(i);
    const std::string cmd = "cd /tmp && " IJPF_BINARY " run " IJPF_SOURCE_DIR "/scenarios/icra_c.yaml --seed 7 --no-video --quiet --out " +
                            out + " > /dev/null";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    m[i] = read_json(out + "/metrics.json");
    std::filesystem::remove_all(out);
    ASSERT_TRUE(m[i].contains("wall_time_s"));
    m[i].erase("wall_time_s");
    m[i]["identification"].erase("filter_hz");
  }
  EXPECT_EQ(m[0], m[1]) << m[0].dump() << "\n" << m[1].dump();
  EXPECT_EQ(m[0]["waypoints_reached"], m[0]["waypoints_total"]);
}

// A scenario whose object file is missing: exit 2 and one line naming every path tried.
TEST(Scenario, AMissingObjectFileNamesEveryPathTried) {
  const std::string dir = ::testing::TempDir() + "ijpf_missing_" + std::to_string(getpid());
  std::filesystem::create_directories(dir);
  std::ofstream(dir + "/s.yaml") << "name: t\nobject: objects/nope.urdf\npath: {kind: text, text: \"I\"}\n";
  const std::string err = dir + "/err.txt";
  const std::string cmd = "cd /tmp && " IJPF_BINARY " run " + dir + "/s.yaml --quiet 2> " + err;
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  std::ifstream in(err);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find(dir + "/objects/nope.urdf"), std::string::npos) << text;
  EXPECT_NE(text.find(IJPF_SOURCE_DIR "/objects/nope.urdf"), std::string::npos) << text;
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), 1) << text;
  std::filesystem::remove_all(dir);
}

// ijpf bench table2 on one row, one seed, one setting: the run it starts, its table and its JSON
// agree with the run's own metrics.json.
TEST(Scenario, TableTwoAggregatesItsRuns) {
  const std::string out = ::testing::TempDir() + "ijpf_table2_" + std::to_string(getpid());
  const std::string cmd = "cd /tmp && " IJPF_BINARY " bench table2 --seeds 3 --rows heart_small --settings paper --jobs 1 --out " +
                          out + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const nlohmann::json run = read_json(out + "/paper/heart_small-3/metrics.json");
  EXPECT_EQ(run["seed"], 3);
  EXPECT_EQ(run["waypoint_spacing_mm"], 0.5);  // the paper's setting was passed on
  const nlohmann::json table = read_json(out + "/paper.json");
  ASSERT_EQ(table["rows"].size(), 1u);
  const nlohmann::json& row = table["rows"][0];
  EXPECT_EQ(row["row"], "Small Heart");
  EXPECT_EQ(row["completed"], 1);
  EXPECT_EQ(row["moves"]["mean"], run["identification"]["iterations"]);
  EXPECT_DOUBLE_EQ(row["step_result_mm"]["y"]["mean"].get<double>(), run["stepwise_error_mm"]["step_result"]["y"]["mean"].get<double>());
  EXPECT_EQ(row["paper_mm"]["x"]["mean"], 0.314);  // Table II's small heart
  std::ifstream md(out + "/paper.md");
  const std::string text((std::istreambuf_iterator<char>(md)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("| Small Heart | 1/1 |"), std::string::npos) << text;
  std::filesystem::remove_all(out);
}

// ijpf bench run (issue 15): the phases tile the run, in sim time and in wall time; the whole
// run's sim time is the run's own (metrics.json); in the path phase each control step is one
// physics call, one render and one track; no part takes longer than its phase.
TEST(Scenario, BenchRunTimesEveryPhaseOfTheRun) {
  const std::string out = ::testing::TempDir() + "ijpf_bench_run_" + std::to_string(getpid());
  const std::string cmd = "cd " IJPF_SOURCE_DIR " && " IJPF_BINARY " bench run scenarios/heart_small.yaml --video off --out " + out +
                          " > " + out + ".json 2> /dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const nlohmann::json j = read_json(out + ".json");
  ASSERT_EQ(j["runs"].size(), 1u);
  const nlohmann::json& r = j["runs"][0];
  EXPECT_EQ(r["exit_code"], 0);
  ASSERT_EQ(r["phases"].size(), 3u);
  double sim = 0, wall = 0;
  for (const nlohmann::json& p : r["phases"]) {
    sim += p["sim_s"].get<double>();
    wall += p["wall_s"].get<double>();
    double parts = 0;
    for (const auto& [name, part] : p["parts"].items())
      if (name != "outside render") parts += part["wall_s"].get<double>();
    EXPECT_LE(parts, p["wall_s"].get<double>() + 0.005) << p["phase"];
  }
  EXPECT_EQ(r["phases"][0]["phase"], "grasp");
  EXPECT_EQ(r["phases"][2]["phase"], "path");
  EXPECT_NEAR(sim, r["whole"]["sim_s"].get<double>(), 0.003);
  EXPECT_NEAR(wall, r["whole"]["wall_s"].get<double>(), 0.003);
  const nlohmann::json m = read_json(out + "/metrics.json");
  EXPECT_NEAR(r["whole"]["sim_s"].get<double>(), m["sim_time_s"].get<double>(), 0.051);
  const nlohmann::json& path = r["phases"][2]["parts"];
  EXPECT_EQ(path["physics"]["calls"], m["control_steps"].get<int>() + 1);  // the return home, then each step
  EXPECT_EQ(path["palm render"]["calls"], path["physics"]["calls"]);
  EXPECT_EQ(path["track"]["calls"], path["physics"]["calls"]);
  EXPECT_EQ(path["outside render"]["calls"], 0);  // no video
  std::filesystem::remove_all(out);
  std::filesystem::remove(out + ".json");
}

// A child ijpf, its stderr in a file, for the tests that signal it or race it.
struct Child {
  pid_t pid = -1;
  std::string err;
  int wait() {
    int status = 0;
    ::waitpid(pid, &status, 0);
    // Killed by a signal (no handler ran): 256 + the signal, which no exit status can be, so
    // a test that expects 130 from a handler cannot pass on a process SIGINT merely killed.
    return WIFEXITED(status) ? WEXITSTATUS(status) : 256 + WTERMSIG(status);
  }
  std::string text() const {
    std::ifstream in(err);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  // Waits (up to `seconds`) until stderr holds `what`.
  bool await(const std::string& what, double seconds) const {
    for (int i = 0; i < seconds * 100; ++i) {
      if (text().find(what) != std::string::npos) return true;
      ::usleep(10000);
    }
    return false;
  }
};

Child start(const std::vector<std::string>& args, const std::string& err) {
  Child c;
  c.err = err;
  c.pid = ::fork();
  if (c.pid == 0) {
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(fd, 2);
    if (::chdir(IJPF_SOURCE_DIR) != 0) std::_Exit(126);
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  return c;
}

int video_frames(const std::string& file) {
  cv::VideoCapture v(file);
  if (!v.isOpened()) return -1;
  int n = 0;
  cv::Mat f;
  while (v.read(f)) ++n;
  return n;
}

int csv_rows(const std::string& file) {
  std::ifstream in(file);
  std::string line;
  int n = -1;  // the header
  while (std::getline(in, line)) ++n;
  return n;
}

// SIGINT during the path on the twin (issue 14): the run stops at its next step, exit 130, and
// its folder holds what was done: path.csv up to there, a finalised tracking.mp4 with a frame
// per row, metrics.json with "stopped": "SIGINT". SIGTERM during identification: exit 143,
// metrics.json with what identification had done and no path.
TEST(Scenario, AStoppedRunKeepsWhatItDid) {
  const std::string base = ::testing::TempDir() + "ijpf_stop_" + std::to_string(getpid());
  {
    const std::string out = base + "_path";
    Child c = start({IJPF_BINARY, "run", "scenarios/heart_small.yaml", "--out", out}, base + "_path.err");
    ASSERT_TRUE(c.await("path: 421 waypoints", 60)) << c.text();
    ::usleep(1500000);
    ::kill(c.pid, SIGINT);
    EXPECT_EQ(c.wait(), 130) << c.text();
    EXPECT_NE(c.text().find("stopped by SIGINT: torque off"), std::string::npos) << c.text();
    const nlohmann::json m = read_json(out + "/metrics.json");
    EXPECT_EQ(m["stopped"], "SIGINT");
    const int rows = csv_rows(out + "/path.csv");
    EXPECT_GT(rows, 3);
    EXPECT_EQ(m["control_steps"].get<int>(), rows);
    EXPECT_LT(m["waypoints_reached"].get<int>(), 421);
    EXPECT_EQ(video_frames(out + "/tracking.mp4"), rows);
    EXPECT_TRUE(std::filesystem::exists(out + "/path.png"));
    for (const auto& e : std::filesystem::directory_iterator(out))
      EXPECT_EQ(e.path().filename().string().rfind(".partial", 0), std::string::npos) << e.path();
    std::filesystem::remove_all(out);
  }
  {
    const std::string out = base + "_identify";
    Child c = start({IJPF_BINARY, "run", "scenarios/heart_small.yaml", "--out", out}, base + "_identify.err");
    ASSERT_TRUE(c.await("move 2:", 60)) << c.text();
    ::kill(c.pid, SIGTERM);
    EXPECT_EQ(c.wait(), 143) << c.text();
    const nlohmann::json m = read_json(out + "/metrics.json");
    EXPECT_EQ(m["stopped"], "SIGTERM");
    EXPECT_GE(m["identification"]["iterations"].get<int>(), 2);
    EXPECT_EQ(m["waypoints_reached"], 0);
    EXPECT_EQ(m["waypoints_total"], 421);
    EXPECT_TRUE(m["path_error_mm"]["mean"].is_null());
    EXPECT_FALSE(std::filesystem::exists(out + "/tracking.mp4"));  // no path, no video
    std::filesystem::remove_all(out);
  }
  std::filesystem::remove(base + "_path.err");
  std::filesystem::remove(base + "_identify.err");
}

// Two runs into one folder at once: the second is refused at once (exit 2, the holder's PID),
// the first finishes undisturbed.
TEST(Scenario, ASecondRunIntoABusyFolderIsRefused) {
  const std::string out = ::testing::TempDir() + "ijpf_busy_" + std::to_string(getpid());
  Child first = start({IJPF_BINARY, "identify", "scenarios/heart_small.yaml", "--out", out}, out + "_1.err");
  ASSERT_TRUE(first.await("configuring", 30)) << first.text();
  // The first is held still while the second tries (however slow the machine, it still holds
  // the lock), then let go.
  ::kill(first.pid, SIGSTOP);
  Child second = start({IJPF_BINARY, "identify", "scenarios/heart_small.yaml", "--seed", "2", "--out", out}, out + "_2.err");
  EXPECT_EQ(second.wait(), 2);
  ::kill(first.pid, SIGCONT);
  EXPECT_NE(second.text().find("in use by another run (PID " + std::to_string(first.pid) + ")"), std::string::npos) << second.text();
  EXPECT_EQ(first.wait(), 0) << first.text();
  EXPECT_EQ(read_json(out + "/jinv.json")["seed"], 1);
  std::filesystem::remove_all(out);
  std::filesystem::remove(out + "_1.err");
  std::filesystem::remove(out + "_2.err");
}

}  // namespace
