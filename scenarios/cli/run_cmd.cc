// `ijpf run SCENARIO.yaml` and `ijpf identify SCENARIO.yaml`: options and wiring only. The
// experiment itself (identification, the path, the recorders) is the scenarios library's
// run_experiment (scenarios/include/ijpf/scenarios/experiment.h).

#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>

#include "commands.h"
#include "ijpf/control/path.h"
#include "ijpf/filter/prior.h"
#include "ijpf/hal/stop.h"
#include "ijpf/scenarios/experiment.h"
#include "ijpf/scenarios/scenario.h"

namespace ijpf::cli {
namespace {

using scenarios::ScenarioError;

struct RunOptions {
  std::string scenario;
  std::optional<std::string> seed;  // text: parsed strictly (CLI11 would wrap -1 and saturate 1e23)
  std::vector<std::string> sets;
  bool no_video = false;
  bool whole_frames = false;
  bool quiet = false;
  bool identify_only = false;  // `ijpf identify`: Algorithm 1 only, writes jinv.json
  std::string out;
  scenarios::BackendOptions backend;
};

int run_scenario(const RunOptions& o) {
  scenarios::Scenario sc = scenarios::load_scenario(o.scenario, o.sets);
  if (o.seed) {
    try {
      sc.seed = scenarios::parse_uint64(*o.seed);
    } catch (const ScenarioError& e) {
      throw std::invalid_argument(std::string("--seed: ") + e.what());
    }
  }
  scenarios::RunOptions ro;
  ro.backend = o.backend;
  ro.out = o.out;
  ro.video = !o.no_video;
  ro.windowed_reads = !o.whole_frames;
  ro.identify_only = o.identify_only;
  ro.progress = o.quiet ? nullptr : stderr;
  // SIGINT and SIGTERM stop the run at its next step: torque off, outputs written, exit 130 / 143.
  hal::install_stop_signals();
  const scenarios::RunReport r = scenarios::run_experiment(sc, ro);
  // Why a run ended early, on one line even when quiet (what was done is in its folder).
  if (!r.outcome.ok()) std::fprintf(stderr, "ijpf: %s (what was done is in %s)\n", r.outcome.message.c_str(), r.out.c_str());
  std::cout << r.summary.dump() << std::endl;
  return r.exit_code;
}

}  // namespace

CLI::Option* add_seed_option(CLI::App* app, std::uint64_t* seed, const std::string& description) {
  return app
      ->add_option_function<std::string>(
          "--seed",
          [seed](const std::string& v) {
            try {
              *seed = scenarios::parse_uint64(v);
            } catch (const ScenarioError& e) {
              throw CLI::ValidationError("--seed", e.what());
            }
          },
          description)
      ->default_str(std::to_string(*seed));
}

void add_run_like(CLI::App& app, Run* run, bool identify_only) {
  CLI::App* c = identify_only
                    ? app.add_subcommand("identify", "Self-identify only (Algorithm 1): writes DIR/jinv.json")
                    : app.add_subcommand("run", "Run a scenario: self-identify, then move the POM along its path");
  auto o = std::make_shared<RunOptions>();
  o->identify_only = identify_only;
  c->add_option("scenario", o->scenario, "Scenario file (YAML)")->required();
  c->add_option("--hal", o->backend.hal, "Backend: sim or dynamixel")->check(CLI::IsMember({"sim", "dynamixel"}))->capture_default_str();
  c->add_option("--out", o->out, "Output folder (default runs/<scenario>-<seed>/)");
  c->add_option_function<std::string>(
      "--seed", [o](const std::string& v) { o->seed = v; }, "Seed (overrides the scenario's)");
  c->add_option("--set", o->sets, "Override a scenario key: key=value (e.g. filter.particles=2000)");
  if (!identify_only) c->add_flag("--no-video", o->no_video, "Do not write tracking.mp4");
  c->add_flag("--whole-frames", o->whole_frames,
              "--hal sim: render every palm frame whole (as with a video), not only the window the tracker searches");
  c->add_option("--hardware", o->backend.hardware, "--hal dynamixel: the hand's hardware file (servos, bus, camera)")->capture_default_str();
  c->add_option("--port", o->backend.overrides.port, "--hal dynamixel: serial port (overrides the hardware file)");
  c->add_option("--baud", o->backend.overrides.baud, "--hal dynamixel: baud rate (overrides the hardware file)");
  c->add_option("--camera", o->backend.overrides.camera, "--hal dynamixel: camera index, path or URL (overrides the hardware file)");
  c->add_option("--calibration", o->backend.overrides.calibration, "--hal dynamixel: OpenCV calibration file (overrides the hardware file)");
  c->add_flag("--quiet", o->quiet, "No progress on stderr");
  c->callback([run, o] {
    *run = [o] {
      try {
        return run_scenario(*o);
      } catch (const ScenarioError& e) {
        throw std::invalid_argument(e.what());
      } catch (const control::PathError& e) {
        throw std::invalid_argument(o->scenario + ": path: " + e.what());
      } catch (const filter::PriorError& e) {
        throw std::invalid_argument(e.what());
      }
    };
  });
}

void add_run(CLI::App& app, Run* run) {
  add_run_like(app, run, false);
  add_run_like(app, run, true);
}

}  // namespace ijpf::cli
