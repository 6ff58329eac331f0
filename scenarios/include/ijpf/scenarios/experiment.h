// A scenario end to end, as `ijpf run` and `ijpf identify` run it: the backend from the
// scenario, the tracker, the estimator, identification, the path, and the recorders that write
// the outputs. Another program runs a scenario in a few lines:
//
//   auto sc = ijpf::scenarios::load_scenario("scenarios/icra_c.yaml");
//   ijpf::scenarios::RunOptions o;
//   o.out = "runs/my-c";
//   ijpf::scenarios::RunReport r = ijpf::scenarios::run_experiment(sc, o);
//
// The pieces are public too, for loops of one's own: make_backend (backend.h), make_tracker,
// make_estimator, shape_of and the settings below, identify and follow (loop.h), the recorders.
#pragma once

#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "ijpf/filter/estimator.h"
#include "ijpf/filter/prior.h"
#include "ijpf/hal/tracker.h"
#include "ijpf/scenarios/backend.h"
#include "ijpf/scenarios/loop.h"
#include "ijpf/scenarios/scenario.h"

namespace ijpf::scenarios {

struct RunOptions {
  BackendOptions backend;
  std::string out;             // output folder; empty: runs/<name>-<seed>/
  bool video = true;           // tracking.mp4
  bool identify_only = false;  // Algorithm 1 only: jinv.json instead of the path's outputs
  std::FILE* progress = stderr;  // null: quiet
  std::vector<Observer*> observers;  // more observers of the loop (called after the recorders)
  bool search_near_last = true;      // the tracker searches around its last find first (TrackerSettings)
  // The loop asks the camera for the tracker's search window only (HandLoop::set_windowed_reads:
  // the twin then renders just that window). Off whenever a video is written; an observer in
  // `observers` that shows or records the image must set it false.
  bool windowed_reads = true;
};

struct RunReport {
  int exit_code = 0;          // 0: every waypoint reached (identify: converged); 1: not
  std::string out;            // the output folder
  nlohmann::json summary;     // metrics.json, or identify's one-line summary
  Outcome outcome;            // how the last stage ended
};

// Throws ScenarioError, filter::PriorError, control::PathError or std::invalid_argument on bad
// input (before anything moves), std::runtime_error when the backend cannot start or a stage
// fails before the path (nothing written then); a path cut short is written and reported.
RunReport run_experiment(const Scenario& scenario, const RunOptions& options);

// The scenario's estimator on the prior (filter.estimator, particles, sigma, epsilon), its
// random stream seeded from the scenario.
std::unique_ptr<filter::Estimator> make_estimator(const Scenario& scenario, const filter::Prior& prior);
// The tracker of the object's tag on the hand's camera (position only for a 3-D estimator).
std::unique_ptr<hal::TagTracker> make_tracker(const hal::Hand& hand, const sim::ObjectModel& object, int pose_dims,
                                              bool search_near_last = true);
// The scenario's path, resampled at its spacing, with its defining points. Throws ScenarioError
// for a path wider than kMaxPathExtentMm or of more than kMaxWaypoints waypoints.
constexpr double kMaxPathExtentMm = 100;
using control::kMaxWaypoints;
Shape shape_of(const Scenario& scenario);
IdentifySettings identify_settings(const Scenario& scenario);
FollowSettings follow_settings(const Scenario& scenario);
// The scenario's online estimator for the path (filter.online; null for off), started from the
// belief identification left (its estimate and spread).
std::unique_ptr<filter::Estimator> make_online_estimator(const Scenario& scenario, const Identification& id);
// The exploration's random stream (the seed's, stream "explore").
filter::Rng exploration_rng(const Scenario& scenario);

}  // namespace ijpf::scenarios
