// `ijpf bench hil`: hardware in the loop on the twin. For each scenario and seed, the run with
// `--hal sim`, then the same scenario and seed through `ijpf twin-server` (its servos on a
// pseudo-terminal, its camera as MJPEG over HTTP, in real time) and `ijpf run --hal dynamixel`,
// each in a process of its own, one after the other (a real-time run must not share its cores
// with another). OUT/hil.md holds the comparison (identification moves, path and waypoint
// errors) with the Dynamixel backend's latencies and fault counts; OUT/hil.json the same.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "commands.h"
#include "ijpf/hal/stop.h"
#include "ijpf/scenarios/scenario.h"

namespace ijpf::cli {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Options {
  std::vector<std::string> scenarios;  // files or Table II stems
  std::vector<std::uint64_t> seeds = {1, 2};
  std::string hardware = "hal/config/model_o_xm430.yaml";
  double bus_fault_rate = 0, frame_fault_rate = 0;
  double tolerance = 0.3;
  int jpeg_quality = 0;  // 0: the twin server's default
  std::string out = "runs/hil";
  std::vector<std::string> sets;
};

const char* const kTable2[] = {"icra_i", "icra_c", "icra_r", "icra_a", "heart_big", "heart_small", "star_pear", "brush"};

// Waits for the child; -1 if it is still running after `timeout_s`. The exit code, or 128 + the
// signal that ended it.
int wait_for(pid_t pid, double timeout_s) {
  const auto end = Clock::now() + std::chrono::duration<double>(timeout_s);
  for (;;) {
    int status = 0;
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (r < 0) throw std::runtime_error(std::string("bench hil: waitpid: ") + std::strerror(errno));
    if (Clock::now() >= end) return -1;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
}

// Stops a child with SIGINT (its clean stop), then SIGKILL if it does not end in 20 s.
int stop_child(pid_t pid) {
  ::kill(pid, SIGINT);
  int rc = wait_for(pid, 20);
  if (rc < 0) {
    ::kill(pid, SIGKILL);
    rc = wait_for(pid, 5);
  }
  return rc;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception&) {
    return nullptr;
  }
}


std::string f3(double v, int digits = 3) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

struct Result {
  std::string row, scenario;
  std::uint64_t seed = 0;
  int sim_exit = -1, hil_exit = -1, server_exit = -1;
  nlohmann::json sim, hil, server;
  bool moves_ok = false, path_ok = false;
  std::string note;
};

std::string last_line(const std::string& log) {
  std::ifstream in(log);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

int bench_hil(const Options& o) {
  hal::install_stop_signals();
  const std::string self = fs::read_symlink("/proc/self/exe").string();
  std::vector<std::string> files = o.scenarios;
  if (files.empty())
    for (const char* stem : kTable2) files.push_back(std::string("scenarios/") + stem + ".yaml");
  for (std::string& f : files)
    if (!fs::exists(f) && fs::exists("scenarios/" + f + ".yaml")) f = "scenarios/" + f + ".yaml";
  for (const std::string& f : files)
    if (!fs::exists(f)) throw std::invalid_argument("bench hil: " + f + ": no such scenario file");
  const std::string hardware = scenarios::find_file(o.hardware, "--hardware", "bench hil");
  if (!(o.tolerance > 0)) throw std::invalid_argument("bench hil: --tolerance: expected above 0");
  fs::create_directories(o.out + "/sim");
  fs::create_directories(o.out + "/hil");
  const auto started = Clock::now();
  std::vector<Result> results;
  std::size_t done = 0;
  const std::size_t total = files.size() * o.seeds.size();
  for (const std::string& file : files) {
    for (std::uint64_t seed : o.seeds) {
      if (hal::stop_requested()) break;
      Result r;
      r.scenario = file;
      r.row = fs::path(file).stem().string();
      r.seed = seed;
      const std::string id = r.row + "-" + std::to_string(seed);
      const std::string sim_dir = o.out + "/sim/" + id, hil_dir = o.out + "/hil/" + id;
      auto with_sets = [&](std::vector<std::string> a) {
        for (const auto& s : o.sets) a.insert(a.end(), {"--set", s});
        return a;
      };
      // The twin alone.
      std::fprintf(stderr, "bench hil: %zu of %zu: %s seed %llu with --hal sim\n", done + 1, total, r.row.c_str(),
                   static_cast<unsigned long long>(seed));
      fs::remove_all(sim_dir);
      r.sim_exit = wait_for(spawn_logged(with_sets({self, "run", file, "--seed", std::to_string(seed), "--no-video", "--quiet",
                                                    "--out", sim_dir}),
                                         sim_dir + ".log", "bench hil"),
                            3600);
      r.sim = read_json(sim_dir + "/metrics.json");
      // The twin server and the Dynamixel backend.
      std::fprintf(stderr, "bench hil: %zu of %zu: %s seed %llu through the twin server (real time)\n", done + 1, total,
                   r.row.c_str(), static_cast<unsigned long long>(seed));
      fs::remove_all(hil_dir);
      const std::string link = fs::absolute(hil_dir + ".pty").string(), ready = hil_dir + ".ready",
                        calibration = hil_dir + ".calibration.yaml", summary = hil_dir + ".server.json";
      for (const auto& p : {link, ready, summary}) fs::remove(p);
      std::vector<std::string> server_args = with_sets({self, "twin-server", file, "--seed", std::to_string(seed), "--hardware",
                                                        hardware, "--link", link, "--calibration-out", calibration,
                                                        "--ready-file", ready, "--summary", summary, "--truth",
                                                        hil_dir + ".truth.csv"});
      if (o.bus_fault_rate > 0) server_args.insert(server_args.end(), {"--bus-fault-rate", std::to_string(o.bus_fault_rate)});
      if (o.jpeg_quality > 0) server_args.insert(server_args.end(), {"--jpeg-quality", std::to_string(o.jpeg_quality)});
      if (o.frame_fault_rate > 0)
        server_args.insert(server_args.end(), {"--frame-fault-rate", std::to_string(o.frame_fault_rate)});
      const pid_t server = spawn_logged(server_args, hil_dir + ".server.log", "bench hil");
      const auto give_up = Clock::now() + std::chrono::seconds(300);
      while (!fs::exists(ready) && Clock::now() < give_up && !hal::stop_requested()) {
        const int rc = wait_for(server, 0.1);
        if (rc >= 0) {
          r.server_exit = rc;
          break;
        }
      }
      std::string url;
      {
        std::ifstream in(ready);
        std::string key, value;
        while (in >> key >> value)
          if (key == "camera") url = value;
      }
      if (url.empty()) {
        r.note = "the twin server did not start: " + last_line(hil_dir + ".server.log");
        if (r.server_exit < 0) r.server_exit = stop_child(server);
      } else {
        r.hil_exit = wait_for(spawn_logged(with_sets({self, "run", file, "--seed", std::to_string(seed), "--hal", "dynamixel",
                                                      "--hardware", hardware, "--port", link, "--camera", url, "--calibration",
                                                      calibration, "--no-video", "--quiet", "--out", hil_dir}),
                                           hil_dir + ".log", "bench hil"),
                              3600);
        r.server_exit = stop_child(server);
        if (r.hil_exit != 0) r.note = last_line(hil_dir + ".log");
      }
      r.hil = read_json(hil_dir + "/metrics.json");
      r.server = read_json(summary);
      const double ms = json_number(r.sim, {"identification", "iterations"}), mh = json_number(r.hil, {"identification", "iterations"});
      const double ps = json_number(r.sim, {"path_error_mm", "mean"}), ph = json_number(r.hil, {"path_error_mm", "mean"});
      r.moves_ok = std::isfinite(ms) && std::isfinite(mh) && std::abs(mh - ms) <= o.tolerance * ms;
      r.path_ok = std::isfinite(ps) && std::isfinite(ph) && std::abs(ph - ps) <= o.tolerance * ps;
      std::fprintf(stderr, "bench hil: %s seed %llu: sim exit %d, %s moves, path error %s mm; dynamixel exit %d, %s moves, path error %s mm\n",
                   r.row.c_str(), static_cast<unsigned long long>(seed), r.sim_exit, f3(ms, 0).c_str(), f3(ps).c_str(),
                   r.hil_exit, f3(mh, 0).c_str(), f3(ph).c_str());
      results.push_back(std::move(r));
      ++done;
    }
  }

  // The report.
  char date[32];
  const std::time_t t = std::time(nullptr);
  std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&t));
  std::ostringstream cmd;
  cmd << "ijpf bench hil";
  for (const auto& f : o.scenarios) cmd << " " << f;
  cmd << " --seeds ";
  for (std::size_t i = 0; i < o.seeds.size(); ++i) cmd << (i ? "," : "") << o.seeds[i];
  cmd << " --hardware " << o.hardware;
  if (o.bus_fault_rate > 0) cmd << " --bus-fault-rate " << o.bus_fault_rate;
  if (o.frame_fault_rate > 0) cmd << " --frame-fault-rate " << o.frame_fault_rate;
  if (o.jpeg_quality > 0) cmd << " --jpeg-quality " << o.jpeg_quality;
  for (const auto& s : o.sets) cmd << " --set " << s;
  std::ostringstream md;
  md << "`" << cmd.str() << "` (" << date << ", " << machine() << ", one run at a time, "
     << f3(std::chrono::duration<double>(Clock::now() - started).count() / 60, 1) << " min). Each row: the scenario and seed with `--hal sim`, "
     << "then through `ijpf twin-server` and `ijpf run --hal dynamixel` in real time. Within " << f3(100 * o.tolerance, 0)
     << "%: identification moves and mean path error against `--hal sim`.\n\n"
     << "| scenario | seed | sim: moves | sim: path error (mm) | sim: waypoint error (mm) | dynamixel: exit | moves | path error (mm) | waypoint error (mm) | within | "
        "bus: failed attempts / transactions | feedback read (ms, mean / max) | control period (ms, mean / max) | frame age at use (ms, mean / max) | server frame latency (ms, mean / max) | frames dropped / late (server) | camera gaps (client) |\n"
     << "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
  nlohmann::json out = nlohmann::json::array();
  int failures = 0;
  for (const Result& r : results) {
    const nlohmann::json& c = r.hil.is_object() && r.hil.contains("hal_counters") ? r.hil["hal_counters"] : nlohmann::json::object();
    const bool ok = r.sim_exit == 0 && r.hil_exit == 0 && r.moves_ok && r.path_ok;
    if (!ok) ++failures;
    auto pair = [&](const char* a, const char* b, int digits) {
      return f3(json_number(c, {a}), digits) + " / " + f3(json_number(c, {b}), digits);
    };
    md << "| " << r.row << " | " << r.seed << " | " << f3(json_number(r.sim, {"identification", "iterations"}), 0) << " | "
       << f3(json_number(r.sim, {"path_error_mm", "mean"})) << " | " << f3(json_number(r.sim, {"waypoint_error_mm", "mean"})) << " | " << r.hil_exit
       << " | " << f3(json_number(r.hil, {"identification", "iterations"}), 0) << " | " << f3(json_number(r.hil, {"path_error_mm", "mean"})) << " | "
       << f3(json_number(r.hil, {"waypoint_error_mm", "mean"})) << " | "
       << (ok ? "yes" : std::string("no") + (r.moves_ok ? "" : " (moves)") + (r.path_ok ? "" : " (path error)")) << " | "
       << pair("bus_failed_attempts", "bus_transactions", 0) << " | " << pair("feedback_read_ms_mean", "feedback_read_ms_max", 1)
       << " | " << pair("control_period_ms_mean", "control_period_ms_max", 1) << " | "
       << pair("camera_frame_age_ms_mean", "camera_frame_age_ms_max", 1) << " | "
       << f3(json_number(r.server, {"frame_latency_ms", "mean"}), 1) << " / " << f3(json_number(r.server, {"frame_latency_ms", "max"}), 1) << " | "
       << f3(json_number(r.server, {"frames_dropped"}), 0) << " / " << f3(json_number(r.server, {"frames_late"}), 0) << " | "
       << f3(json_number(c, {"camera_gaps"}), 0) << " |\n";
    out.push_back({{"scenario", r.scenario}, {"seed", r.seed}, {"sim_exit", r.sim_exit}, {"dynamixel_exit", r.hil_exit},
                   {"server_exit", r.server_exit}, {"within", ok}, {"note", r.note}, {"sim", r.sim}, {"dynamixel", r.hil},
                   {"server", r.server}});
  }
  for (const Result& r : results)
    if (!r.note.empty()) md << "\n- " << r.row << " seed " << r.seed << ": " << r.note;
  md << "\n";
  std::ofstream(o.out + "/hil.md") << md.str();
  std::ofstream(o.out + "/hil.json") << out.dump(2) << "\n";
  std::fprintf(stderr, "bench hil: %s/hil.md and hil.json written; %zu of %zu within\n", o.out.c_str(), results.size() - failures,
               results.size());
  std::fputs(md.str().c_str(), stdout);
  if (hal::stop_requested()) return 128 + hal::stop_signal();
  return failures ? 1 : 0;
}

}  // namespace

void add_bench_hil(CLI::App& bench, Run* run) {
  CLI::App* c = bench.add_subcommand(
      "hil", "Scenarios through the twin server and the Dynamixel backend in real time, beside --hal sim (OUT/hil.md)");
  auto o = std::make_shared<Options>();
  c->add_option("scenarios", o->scenarios, "Scenario files or Table II stems (default: Table II's eight)");
  c->add_option("--seeds", o->seeds, "Seeds (a list: 1,2)")->delimiter(',')->capture_default_str();
  c->add_option("--hardware", o->hardware, "Hardware file of the servos (XM430: Protocol 2.0; MX-28: 1.0)")->capture_default_str();
  c->add_option("--bus-fault-rate", o->bus_fault_rate, "Fraction of bus answers the twin server faults")->capture_default_str();
  c->add_option("--frame-fault-rate", o->frame_fault_rate, "Fraction of camera frames it drops or sends late")->capture_default_str();
  c->add_option("--jpeg-quality", o->jpeg_quality, "JPEG quality of the camera stream (0: the twin server's default)")
      ->check(CLI::Range(0, 100));
  c->add_option("--tolerance", o->tolerance, "Relative difference allowed in moves and path error")->capture_default_str();
  c->add_option("--out", o->out, "Output folder")->capture_default_str();
  c->add_option("--set", o->sets, "Override a scenario key in every run: key=value");
  c->callback([run, o] { *run = [o] { return bench_hil(*o); }; });
}

}  // namespace ijpf::cli
