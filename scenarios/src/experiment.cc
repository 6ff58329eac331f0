#include "ijpf/scenarios/experiment.h"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "ijpf/control/path.h"
#include "ijpf/filter/linear_posterior.h"
#include "ijpf/filter/online.h"
#include "ijpf/filter/particle_filter.h"
#include "ijpf/filter/rng.h"
#include "ijpf/hal/stop.h"
#include "ijpf/scenarios/output.h"
#include "ijpf/scenarios/recorders.h"
#include "ijpf/sim/sim_hand.h"

namespace ijpf::scenarios {
namespace {

control::Path goal_path(const Scenario& s) {
  if (s.path_kind == "text") return control::text_path(s.text, s.height_mm * 1e-3);
  if (s.path_kind == "heart") return control::heart_path(s.width_mm * 1e-3, s.height_mm * 1e-3);
  if (s.path_kind == "star") return control::star_path(s.size_mm * 1e-3, s.tips);
  if (s.path_kind == "brush") return control::brush_path(s.length_mm * 1e-3, s.pitch_mm * 1e-3, s.strokes);
  return control::csv_path(s.files_resolved ? s.csv : find_scenario_file(s, s.csv, "path.file"));
}

}  // namespace

Shape shape_of(const Scenario& s) {
  const control::Path path = goal_path(s);
  // Limits that no hand path comes near, checked before anything is resampled or allocated.
  Eigen::Vector3d lo = path.front(), hi = lo;
  double length = 0;
  for (std::size_t i = 0; i < path.size(); ++i) {
    lo = lo.cwiseMin(path[i]), hi = hi.cwiseMax(path[i]);
    if (i) length += (path[i] - path[i - 1]).norm();
  }
  const double extent_mm = 1e3 * (hi - lo).maxCoeff();
  if (extent_mm > kMaxPathExtentMm)
    throw ScenarioError(s.source + ": path: " + std::to_string(extent_mm) + " mm across; at most " +
                        std::to_string(static_cast<int>(kMaxPathExtentMm)) + " mm (the Model O moves a POM about 15 mm)");
  const double waypoints = path.size() + 1e3 * length / s.spacing_mm;
  if (waypoints > kMaxWaypoints)
    throw ScenarioError(s.source + ": path: about " + std::to_string(static_cast<long long>(waypoints)) + " waypoints (" +
                        std::to_string(1e3 * length) + " mm at control.spacing_mm " + std::to_string(s.spacing_mm) +
                        "); at most " + std::to_string(kMaxWaypoints) + ": a shorter path or a wider spacing");
  Shape shape;
  shape.waypoints = control::resample(path, s.spacing_mm * 1e-3, &shape.defining);
  return shape;
}

std::unique_ptr<filter::Estimator> make_estimator(const Scenario& sc, const filter::Prior& prior) {
  filter::ConvergenceSettings conv;
  conv.epsilon = sc.epsilon;
  if (sc.estimator == "posterior") return std::make_unique<filter::LinearPosterior>(prior, sc.sigma, conv);
  filter::ParticleFilterSettings ps;
  ps.particles = sc.particles;
  ps.sigma = sc.sigma;
  ps.convergence = conv;
  if (sc.estimator == "paper") ps.weighting = filter::ParticleFilterSettings::Weighting::kLatestMove;
  return std::make_unique<filter::ParticleFilter>(prior, ps, filter::Rng(sc.seed, 0x66696c746572ULL));
}

filter::Rng exploration_rng(const Scenario& sc) { return filter::Rng(sc.seed, 0x6578706c6f7265ULL); }

std::unique_ptr<hal::TagTracker> make_tracker(const hal::Hand& hand, const sim::ObjectModel& object, int pose_dims,
                                              bool search_near_last) {
  hal::TrackerSettings ts;
  ts.tag_id = object.tag_id;
  ts.tag_size = object.tag_size;
  ts.X_TP = object.X_TP;
  ts.position_only = pose_dims == 3;  // the estimator and Algorithm 2 use the POM's position only
  ts.search_near_last = search_near_last;
  return std::make_unique<hal::TagTracker>(hand.camera(), ts);
}

IdentifySettings identify_settings(const Scenario& sc) {
  IdentifySettings s;
  s.explore_rad = sc.explore_rad;
  s.min_move_ratio = sc.min_move_ratio;
  s.settle_periods = static_cast<int>(std::lround(sc.settle_s / sc.period_s));
  s.max_iterations = sc.max_iterations;
  s.held_out = sc.held_out;
  return s;
}

FollowSettings follow_settings(const Scenario& sc) {
  FollowSettings s;
  s.follower.tolerance = sc.tolerance_mm * 1e-3;
  s.follower.settle_tolerance = sc.settle_mm * 1e-3;
  s.follower.settle_max_steps = sc.settle_steps;
  s.follower.max_steps_per_waypoint = sc.max_steps_per_waypoint;
  s.follower.max_actuator_step = sc.max_step_rad;
  s.follower.grip_floor = sc.grip_floor_nm;
  s.follower.grip_gain = sc.grip_gain;
  s.follower.grip_ceiling = sc.grip_ceiling_nm;
  s.spacing = sc.spacing_mm * 1e-3;
  s.centre = sc.anchor == "centre";
  s.range = sc.range_rad;
  s.abort_distance = sc.abort_mm * 1e-3;
  s.online_min_move = sc.online_min_move_mm * 1e-3;
  s.trigger.threshold = sc.reid_threshold;
  s.trigger.window = sc.reid_window;
  return s;
}

namespace {

// The scenario's grasp events on the twin, each applied at the first sample at or after its time
// from the path's start; what was applied, and when, for metrics.json.
class GraspEvents : public Observer {
 public:
  GraspEvents(sim::SimHand& twin, std::vector<GraspEvent> events, std::FILE* progress)
      : applied(nlohmann::json::array()), twin_(twin), events_(std::move(events)), progress_(progress) {}
  void on_sample(const Sample& s) override {
    last_ = s.reading.stamp;
    if (t0_ < 0) return;
    const double t = last_ - t0_;
    for (; next_ < events_.size() && t >= events_[next_].at_s - 1e-9; ++next_) apply(events_[next_], t);
  }
  void on_path_start(const PathPlan&) override { t0_ = last_; }
  nlohmann::json applied;

 private:
  void apply(const GraspEvent& e, double t) {
    sim::HandWorld& w = twin_.world();
    std::string what;
    if (e.kind == "push") {
      w.push_object(Eigen::Vector3d(e.force_n[0], e.force_n[1], e.force_n[2]),
                    Eigen::Vector3d(e.torque_nm[0], e.torque_nm[1], e.torque_nm[2]), e.duration_s);
      what = "a push for " + std::to_string(e.duration_s) + " s";
    } else if (e.kind == "friction") {
      w.scale_object_friction(e.friction_scale);
      what = "pad friction x " + std::to_string(e.friction_scale);
    } else {
      int index = -1;
      const auto& tendons = w.model().tendons;
      for (std::size_t k = 0; k < tendons.size(); ++k)
        if (tendons[k].name == e.tendon) index = static_cast<int>(k);
      if (index < 0) throw std::invalid_argument("events: the hand has no tendon named " + e.tendon);
      w.lengthen_tendon(index, e.lengthen_mm * 1e-3);
      what = "the " + e.tendon + " tendon " + std::to_string(e.lengthen_mm) + " mm longer";
    }
    applied.push_back({{"kind", e.kind}, {"at_s", e.at_s}, {"applied_s", std::round(t * 1000) / 1000}});
    if (progress_) std::fprintf(progress_, "event at %.2f s on the path: %s\n", t, what.c_str());
  }
  sim::SimHand& twin_;
  std::vector<GraspEvent> events_;
  std::FILE* progress_;
  std::size_t next_ = 0;
  double last_ = 0, t0_ = -1;
};

}  // namespace

std::unique_ptr<filter::Estimator> make_online_estimator(const Scenario& sc, const Identification& id) {
  if (sc.online == "off") return nullptr;
  // The belief identification left.
  const filter::Prior belief = belief_from(id.jinv, id.spread);
  if (sc.online == "broyden") return std::make_unique<filter::BroydenJacobian>(belief, filter::BroydenSettings{});
  if (sc.online == "particle") {
    // The posterior particle filter from that belief, forgetting as rls does.
    filter::ParticleFilterSettings ps;
    ps.particles = sc.particles;
    ps.sigma = sc.sigma;
    ps.forgetting = sc.online_forgetting;
    return std::make_unique<filter::ParticleFilter>(belief, ps, filter::Rng(sc.seed, 0x6f6e6c696e65ULL));  // "online"
  }
  filter::KalmanSettings k;
  k.sigma = sc.sigma;
  if (sc.online == "rls") k.forgetting = sc.online_forgetting;
  else k.process_std = sc.online_process_std;
  return std::make_unique<filter::KalmanJacobian>(belief, k);
}

RunReport run_experiment(const Scenario& scenario, const RunOptions& o) {
  // Everything that can be wrong with the input, before anything moves or is written.
  Scenario sc = scenario;
  resolve_files(&sc);
  const filter::Prior prior = filter::load_prior(sc.prior);
  if (prior.actuator_count() != 3) throw ScenarioError(sc.source + ": prior: needs 3 actuator rows");
  if (prior.pose_dims() != 3)
    throw ScenarioError(sc.source + ": prior: " + sc.prior + " has " + std::to_string(prior.pose_dims()) +
                        " pose dimensions; identification here measures the POM's position only (3): use a 3-D prior "
                        "such as data/model_o_prior.json");
  const Shape shape = shape_of(sc);
  Backend backend = make_backend(sc, o.backend);
  RunReport report;
  report.out = o.out.empty() ? "runs/" + sc.name + "-" + std::to_string(sc.seed) : o.out;
  // The folder: claimed (writable, not in use) before any work; released when the run ends.
  const OutputFolder folder(report.out);
  const std::string out = report.out;
  auto say = [&](const std::string& m) {
    if (o.progress) std::fprintf(o.progress, "%s\n", m.c_str());
  };
  RunInfo info;
  info.scenario = sc.name;
  info.seed = sc.seed;
  info.particles = sc.estimator == "posterior" ? 0 : sc.particles;
  info.waypoint_spacing_mm = sc.spacing_mm;
  info.waypoints_total = static_cast<int>(shape.waypoints.size());
  info.hal = backend.hand->name();
  if (backend.grasp) info.grasp = to_json(*backend.grasp);
  info.hand = backend.hand.get();
  // Grasp events: the twin's only (a real hand's grasp changes by itself).
  std::unique_ptr<GraspEvents> events;
  if (!sc.events.empty()) {
    auto* twin = dynamic_cast<sim::SimHand*>(backend.hand.get());
    if (!twin) throw ScenarioError(sc.source + ": events: only the twin (--hal sim) can change its grasp on purpose");
    events = std::make_unique<GraspEvents>(*twin, sc.events, o.progress);
    info.events = &events->applied;
  }
  MetricsRecorder metrics(out + "/metrics.json", info, backend.truth.get());
  if (!backend.description.empty() && o.backend.hal != "sim") say(sc.name + ": " + backend.description);
  hal::Hand& hand = *backend.hand;
  say(sc.name + ": configuring the " + hand.name() + " hand" + (backend.truth ? " (grasping " + sc.object + ")" : ""));
  if (hal::Status st = hand.configure(); !st.ok()) {
    if (st.code == hal::Status::Code::kFailed && !backend.truth) throw std::invalid_argument(st.message);
    throw std::runtime_error(st.message);
  }
  if (hal::Status st = hand.activate(); !st.ok()) throw std::runtime_error(st.message);
  // Torque off however this ends: a result, an error, an exception from a recorder.
  struct Deactivate {
    hal::Hand& hand;
    ~Deactivate() { hand.deactivate(); }
  } deactivate_at_exit{hand};
  // The grip guard reads actuator loads: a backend without them cannot run it.
  if (!o.identify_only && (sc.grip_floor_nm > 0 || sc.grip_ceiling_nm > 0)) {
    hal::HandReading r;
    if (hal::Status st = hand.read(&r, nullptr); !st.ok()) throw std::runtime_error(st.message);
    const std::string key = sc.grip_floor_nm > 0 ? "control.grip_floor_nm" : "control.grip_ceiling_nm";
    if (r.efforts.size() != r.positions.size())
      throw ScenarioError(sc.source + ": " + key + ": the " + hand.name() +
                          " backend reports no actuator loads; set it to 0 to run without the grip guard");
  }
  const std::unique_ptr<hal::TagTracker> tracker = make_tracker(hand, backend.object, prior.pose_dims(), o.search_near_last);
  const std::unique_ptr<filter::Estimator> est = make_estimator(sc, prior);
  filter::Rng rng = exploration_rng(sc);

  HandLoop loop(hand, *tracker);
  loop.set_windowed_reads(o.windowed_reads && (!o.video || o.identify_only));
  ProgressPrinter progress(o.progress);
  if (o.progress) loop.add_observer(&progress);
  JinvRecorder jinv(out + "/jinv.json", info, prior.actuators);
  if (o.identify_only) loop.add_observer(&jinv);
  else loop.add_observer(&metrics);
  std::unique_ptr<PathCsvRecorder> csv;
  std::unique_ptr<VideoRecorder> video;
  std::unique_ptr<PathPlotRecorder> plot;
  if (!o.identify_only) {
    csv = std::make_unique<PathCsvRecorder>(out + "/path.csv", backend.truth.get());
    plot = std::make_unique<PathPlotRecorder>(out + "/path.png", sc.name);
    loop.add_observer(csv.get());
    loop.add_observer(plot.get());
    // The video opens as the path starts (its frames are the steps).
    if (o.video) {
      video = std::make_unique<VideoRecorder>(out + "/tracking.mp4", hand.camera(), 1.0 / sc.period_s, backend.truth.get());
      loop.add_observer(video.get());
    }
  }
  if (events) loop.add_observer(events.get());
  for (Observer* ob : o.observers) loop.add_observer(ob);
  // How a run that ends here exits: 128 + the signal for a stop request, else `otherwise`.
  auto exit_code = [](const Outcome& outcome, int otherwise) {
    return outcome.status == StageStatus::kStopped && hal::stop_signal() ? 128 + hal::stop_signal() : otherwise;
  };

  // Self-identification (Algorithm 1 through the HAL).
  const Identification id = identify(loop, *est, rng, identify_settings(sc));
  if (o.identify_only) {
    hand.deactivate();
    say(out + "/jinv.json written");
    report.outcome = id.outcome;
    report.summary = jinv.summary();
    report.exit_code = id.outcome.ok() ? (id.converged ? 0 : 1) : exit_code(id.outcome, 1);
    return report;
  }
  Outcome before_path = id.outcome;
  if (before_path.ok() && sc.require_converged && !id.converged)
    before_path = {StageStatus::kNotConverged,
                   "identification did not converge in " + std::to_string(sc.max_iterations) +
                       " moves; the path needs a converged estimate (control.require_converged: false runs it anyway)"};
  if (!before_path.ok()) {
    // No path: what was done is written all the same (metrics.json says why it stopped).
    hand.deactivate();
    FollowResult none;
    none.outcome = before_path;
    none.stopped = stopped_text(before_path);
    loop.notify([&](Observer& ob) { ob.on_path_end(none); });
    report.outcome = before_path;
    report.summary = metrics.summary();
    report.exit_code = exit_code(before_path, 1);
    return report;
  }

  // Algorithm 2 along the path, with J^+ fixed or learnt on from the control steps.
  const std::unique_ptr<filter::Estimator> online = make_online_estimator(sc, id);
  // Re-identification on the trigger: Algorithm 1's settings and draws, the prior's spread.
  Reidentify reid;
  reid.identify = identify_settings(sc);
  reid.convergence.epsilon = sc.epsilon;
  reid.sigma = sc.sigma;
  reid.prior_std = prior.std;
  reid.rng = &rng;
  reid.max = sc.reid_max;
  reid.only_if_better = sc.reid_adopt == "better";
  const FollowResult fr =
      follow(loop, id.jinv, shape, id.home, follow_settings(sc), online.get(), sc.reidentify ? &reid : nullptr);
  hand.deactivate();
  report.outcome = fr.outcome;
  report.summary = metrics.summary();
  say(out + "/: " + std::to_string(report.summary["waypoints_reached"].get<int>()) + " of " +
      std::to_string(shape.waypoints.size()) + " waypoints reached, path error " +
      std::to_string(metrics.path_error_mean_mm()) + " mm mean");
  report.exit_code = exit_code(fr.outcome, metrics.all_reached() ? 0 : 1);
  return report;
}

}  // namespace ijpf::scenarios
