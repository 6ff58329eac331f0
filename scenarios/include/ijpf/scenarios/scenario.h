// Scenario files (YAML): one experiment, validated key by key. An unknown key or a bad value is
// a ScenarioError whose one-line message names the file and the key; `ijpf run` exits with 2.
#pragma once

#include <cstdint>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace ijpf::scenarios {

class ScenarioError : public std::runtime_error {
 public:
  explicit ScenarioError(const std::string& message);  // made one line (filter/io.h, one_line)
};

// Something that changes the grasp part way along the path, on the twin (issue 19's drift
// scenarios): the controller sees it only through the camera and the servos.
struct GraspEvent {
  double at_s = 0;               // simulated s after the path starts
  std::string kind;              // push, friction, tendon
  std::vector<double> force_n = {0, 0, 0}, torque_nm = {0, 0, 0};  // push: palm frame
  double duration_s = 0;         // push
  double friction_scale = 1;     // friction: of the object's coefficient against the pads
  std::string tendon;            // tendon: thumb, right or left
  double lengthen_mm = 0;        // tendon: it creeps by this much (tension falls)
};

struct Scenario {
  std::string source;  // the file
  // Keys given with --set (a file named there is looked for from the working directory first).
  std::set<std::string> set_on_command_line;
  bool files_resolved = false;  // resolve_files() has run
  std::string name;
  std::string hand = "urdf/model_o.urdf";
  std::string object;  // object URDF
  std::string prior = "data/model_o_prior.json";
  int tag_id = -1;            // pom.tag_id: checked against the object's tag when given
  double tag_size_mm = -1;    // pom.tag_size_mm: likewise
  std::uint64_t seed = 1;

  // filter: the estimator (particle: the paper's method, the default particle filter;
  // paper: Algorithm 1 exactly as printed; posterior: the exact linear-Gaussian posterior)
  std::string estimator = "particle";
  int particles = 10000;
  double explore_rad = 0.03;   // each actuator's exploratory goal, uniform in +-this of the start
  double sigma = 0.003;        // residual std, servo rad (equation 8)
  double epsilon = 0.15;       // relative one-step prediction error for convergence
  int max_iterations = 30;
  int held_out = 3;            // moves kept back to report the estimate's prediction error
  double min_move_ratio = 1.4; // exploratory moves shorter than this * explore_rad are drawn again
  double settle_s = 0.3;       // after each exploratory move, hold this long before sampling the POM
  // Online learning along the path (issue 19): off (identify, then fix J^+), or an estimator
  // that goes on from identification's belief with each control step: rls (recursive least
  // squares, forgetting), kalman (process noise), broyden. kalman is the default: on training
  // seeds 1 to 5 it completed every run and had the lowest path error (BENCHMARKS.md).
  std::string online = "kalman";
  double online_forgetting = 0.95;  // rls
  double online_process_std = 2.0;  // kalman: rad per m per step
  double online_min_move_mm = 0.02; // steps with a shorter POM change are left out
  // Re-identification along the path (issue 19): when the relative prediction error of the J^+
  // in use over the last reid_window informative steps exceeds reid_threshold, hold, run
  // Algorithm 1 again from the current belief, resume; at most reid_max times a path.
  bool reidentify = true;
  double reid_threshold = 1.0;
  int reid_window = 36;
  int reid_max = 3;
  // better: a converged re-identification steers only if it predicts the trigger window's steps
  // better than the J^+ in use; always: every converged one steers.
  std::string reid_adopt = "better";

  // control
  double tolerance_mm = 1.0;
  // The tolerance at the shape's defining points (segment ends), an addition to Algorithm 2;
  // 0: off (the paper's: `tolerance_mm` everywhere).
  double settle_mm = 0.0;
  int settle_steps = 12;       // steps a settle point is held to settle_mm, then to tolerance_mm
  int max_steps_per_waypoint = 50;
  double max_step_rad = 0.02;
  double spacing_mm = 0.5;     // waypoint spacing along the path
  double period_s = 0.12;      // control period (simulated seconds per step)
  double range_rad = 0.6;      // actuator goals stay within +-this of the start
  double abort_mm = 5.0;       // stop when the POM is this far from the goal path
  double grip_floor_nm = 0.2;  // grip guard (FollowerSettings::grip_floor): off at 0
  double grip_gain = 0.05;     // rad per N m
  double grip_ceiling_nm = 0;  // the guard's ceiling (FollowerSettings::grip_ceiling): off at 0
  bool require_converged = true;  // the path only after identification converged (else: stopped, exit 1)

  // path
  std::string path_kind;       // text, heart, star, brush, csv
  std::string text;
  double height_mm = 10;       // text and heart
  double width_mm = 0;         // heart
  double size_mm = 10;         // star diameter
  int tips = 5;
  double length_mm = 8, pitch_mm = 1.5;  // brush
  int strokes = 4;
  std::string csv;
  // Where the shape sits: "start" (its first point is where the POM starts) or "centre" (its
  // bounding box is centred there, and the POM first goes straight to the first point).
  std::string anchor = "centre";

  // grasp
  double holding_tension_n = 50.0;  // tendon tension at which each finger stops closing

  // realism
  double pixel_noise = 2.0;
  double blur = 0.0;
  double light = 1.0;
  double servo_ticks_per_rev = 4096;
  int deadband_ticks = 0;
  // The seed draws the grasp too (realism.vary_grasp), uniformly within these: a trial on a real
  // hand never starts from the same grasp twice. Each range 0, or vary_grasp false: not varied.
  bool vary_grasp = true;
  double placement_mm = 1.5;        // the object's placement between the fingers, +- along x and y of the palm
  double yaw_deg = 5.0;             // its yaw about the palm normal, +-
  double friction_frac = 0.10;      // pad friction, x (1 +- this)
  double mass_frac = 0.10;          // object mass, x (1 +- this)
  double servo_offset_counts = 2.0; // each finger servo's zero offset, +- encoder counts

  // events: the grasp changes along the path (twin only), in order of at_s.
  std::vector<GraspEvent> events;
};

// A seed: a whole number from 0 to 2^64 - 1, in decimal digits; anything else (a sign, a point,
// an exponent, a number too big) is a ScenarioError saying what was expected and what it got.
std::uint64_t parse_uint64(const std::string& text);

// Reads and validates; `sets` are "key=value" overrides (key with dots: filter.particles),
// applied before validation. Names no file but the scenario itself: see resolve_files().
Scenario load_scenario(const std::string& path, const std::vector<std::string>& sets = {});

// The scenario file as load_scenario() reads it, `sets` applied: the merged YAML, emitted in the
// file's key order (a sweep records it as the run's resolved settings). Does not validate.
std::string resolved_scenario_yaml(const std::string& path, const std::vector<std::string>& sets = {});

// Finds the files a scenario names (object, hand, prior, path.file) and replaces each with the
// path found: a relative name is looked for in the scenario file's folder, then in the
// repository's (repository_root()); one given with --set first from the working directory.
// Throws ScenarioError naming the key and every path tried.
void resolve_files(Scenario* scenario);
// One file the scenario names under `key`, found as resolve_files() does.
std::string find_scenario_file(const Scenario& scenario, const std::string& value, const std::string& key);
// The folder relative file names fall back to: $IJPF_ROOT if set, else the source tree this
// build of ijpf came from.
std::string repository_root();
// `name` as resolve_files() would find it (`key` for the message): the working directory, then
// the repository. For files named on the command line (a hardware file).
std::string find_file(const std::string& name, const std::string& key, const std::string& context);

}  // namespace ijpf::scenarios
