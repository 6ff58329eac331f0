// `ijpf twin-server SCENARIO.yaml`: the twin behind a servo bus on a pseudo-terminal and a palm
// camera stream over HTTP, for `ijpf run --hal dynamixel` to drive (scenarios/twin_server.h,
// docs/lab-guide.md section 9). Options and wiring only.

#include <atomic>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "commands.h"
#include "ijpf/hal/stop.h"
#include "ijpf/scenarios/scenario.h"
#include "ijpf/scenarios/twin_server.h"

namespace ijpf::cli {
namespace {

struct Options {
  std::string scenario;
  std::optional<std::string> seed;
  std::vector<std::string> sets;
  scenarios::TwinServerOptions server;
  double usb_latency_ms = 1;
  bool no_wire_timing = false;
  double duration_s = 0;  // 0: until stopped
  std::string ready_file, summary;
  bool quiet = false;
};

nlohmann::json to_json(const scenarios::TwinServerStats& s) {
  auto r2 = [](double v) { return std::round(v * 100) / 100; };
  return {{"sim_time_s", r2(s.sim_time_s)},
          {"wall_time_s", r2(s.wall_time_s)},
          {"max_lag_ms", r2(s.max_lag_s * 1e3)},
          {"frames_rendered", s.frames_rendered},
          {"frames_sent", s.frames_sent},
          {"frames_dropped", s.frames_dropped},
          {"frames_late", s.frames_late},
          {"frames_superseded", s.frames_superseded},
          {"frame_latency_ms", {{"mean", r2(s.frame_latency_ms_mean)}, {"max", r2(s.frame_latency_ms_max)}}},
          {"camera_clients", s.clients},
          {"bus_requests", s.bus_requests},
          {"bus_replies", s.bus_replies},
          {"bus_faulted_requests", s.bus_faulted},
          {"finger_torque_on", s.torque_on}};
}

int serve(const Options& o) {
  scenarios::Scenario sc = scenarios::load_scenario(o.scenario, o.sets);
  if (o.seed) {
    try {
      sc.seed = scenarios::parse_uint64(*o.seed);
    } catch (const scenarios::ScenarioError& e) {
      throw std::invalid_argument(std::string("--seed: ") + e.what());
    }
  }
  scenarios::TwinServerOptions so = o.server;
  so.wire_timing = !o.no_wire_timing;
  so.usb_latency_s = o.usb_latency_ms * 1e-3;
  so.progress = o.quiet ? nullptr : stderr;
  hal::install_stop_signals();
  scenarios::TwinServer server(sc, so);
  // For scripts: one line each, once both ports are open (written to a temporary name, then
  // renamed, so a reader never sees half of it).
  if (!o.ready_file.empty()) {
    const std::string tmp = o.ready_file + ".tmp";
    {
      std::ofstream f(tmp);
      f << "port " << server.servo_port() << "\ncamera " << server.camera_url() << "\n";
      if (!f) throw std::runtime_error(tmp + ": cannot write the ready file");
    }
    if (std::rename(tmp.c_str(), o.ready_file.c_str()) != 0) throw std::runtime_error(o.ready_file + ": cannot write the ready file");
  }
  std::atomic<bool> stop{false};
  std::thread timer;
  if (o.duration_s > 0)
    timer = std::thread([&] {
      const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(o.duration_s);
      while (!stop && !hal::stop_requested() && std::chrono::steady_clock::now() < end)
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      stop = true;
    });
  server.run(stop);
  stop = true;
  if (timer.joinable()) timer.join();
  const nlohmann::json summary = to_json(server.stats());
  if (!o.summary.empty()) {
    std::ofstream f(o.summary);
    f << summary.dump(2) << "\n";
    if (!f) throw std::runtime_error(o.summary + ": cannot write the summary");
  }
  if (!o.quiet) std::fprintf(stderr, "twin-server: stopped: %s\n", summary.dump().c_str());
  return 0;
}

}  // namespace

void add_twin_server(CLI::App& app, Run* run) {
  CLI::App* c = app.add_subcommand(
      "twin-server", "Serve the twin as a Model O: its servos on a pseudo-terminal, its palm camera as MJPEG over HTTP");
  auto o = std::make_shared<Options>();
  c->add_option("scenario", o->scenario, "Scenario file (YAML): the object, the trial's grasp, the twin's settings")->required();
  c->add_option_function<std::string>(
      "--seed", [o](const std::string& v) { o->seed = v; }, "Seed (overrides the scenario's): the same trial as --hal sim");
  c->add_option("--set", o->sets, "Override a scenario key: key=value");
  c->add_option("--hardware", o->server.hardware, "Hardware file: servo model and protocol, baud, IDs, directions, open counts")
      ->capture_default_str();
  c->add_option("--link", o->server.link, "A symlink to the servo bus's pseudo-terminal (e.g. /tmp/model_o)");
  c->add_option("--camera-port", o->server.camera_port, "TCP port of the camera stream on 127.0.0.1 (0: any free one)")
      ->capture_default_str();
  c->add_option("--calibration-out", o->server.calibration_out, "Write the camera's intrinsics here (OpenCV calibration file)");
  c->add_option("--camera-fps", o->server.camera_fps, "Camera frame rate")->capture_default_str();
  c->add_option("--jpeg-quality", o->server.jpeg_quality, "JPEG quality of the stream's frames (1 to 100)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  c->add_option("--lockstep", o->server.lockstep_s,
                 "Diagnostic: advance physics this many simulated seconds per goal packet (the client's control period) instead of following the wall clock");
  c->add_option("--speed", o->server.speed, "Simulated seconds per wall second (1: real time, as a physical hand)")
      ->capture_default_str();
  c->add_flag("--no-wire-timing", o->no_wire_timing, "Reply at once instead of at the bus's and USB adapter's timing");
  c->add_option("--usb-latency-ms", o->usb_latency_ms, "The USB adapter's latency timer in the wire timing")->capture_default_str();
  c->add_option("--bus-fault-rate", o->server.bus_fault_rate, "Fraction of bus answers corrupted, dropped or late")
      ->capture_default_str();
  c->add_option("--frame-fault-rate", o->server.frame_fault_rate, "Fraction of camera frames dropped (half) or sent late (half)")
      ->capture_default_str();
  c->add_option("--duration", o->duration_s, "Stop after this many wall seconds (0: until Ctrl-C)")->capture_default_str();
  c->add_option("--ready-file", o->ready_file, "Once serving, write the port and the camera URL here (for scripts)");
  c->add_option("--summary", o->summary, "On stop, write the server's counts here (JSON)");
  c->add_option("--truth", o->server.truth_csv,
                "Write the POM's true position at each frame here (CSV, with the steady clock a client stamps with)");
  c->add_flag("--quiet", o->quiet, "No progress on stderr");
  c->callback([run, o] {
    *run = [o] {
      try {
        return serve(*o);
      } catch (const scenarios::ScenarioError& e) {
        throw std::invalid_argument(e.what());
      }
    };
  });
}

}  // namespace ijpf::cli
