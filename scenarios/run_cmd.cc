// `ijpf run SCENARIO.yaml`: self-identify the hand-object system (Algorithm 1 on the HAL), then
// move the POM along the scenario's path (Algorithm 2), and write metrics.json, path.csv,
// path.png and tracking.mp4 (../shared/design.md). The loop sees only hal::Hand and the tracker.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>

#include "commands.h"
#include "ijpf/control/follower.h"
#include "ijpf/control/metrics.h"
#include "ijpf/control/path.h"
#include "ijpf/filter/io.h"
#include "ijpf/filter/linear_posterior.h"
#include "ijpf/filter/particle_filter.h"
#include "ijpf/filter/prior.h"
#include "ijpf/filter/rng.h"
#include "hardware.h"
#include "ijpf/dynamixel/dynamixel_hand.h"
#include "ijpf/hal/stop.h"
#include "ijpf/hal/tracker.h"
#include "ijpf/hal/video.h"
#include "ijpf/sim/object_model.h"
#include "ijpf/sim/sim_hand.h"
#include "scenario.h"

namespace ijpf::cli {
namespace {

struct RunOptions {
  std::string scenario;
  std::string hal = "sim";
  std::string out;
  std::optional<std::uint64_t> seed;
  std::vector<std::string> sets;
  bool no_video = false;
  bool quiet = false;
  bool identify_only = false;  // `ijpf identify`: Algorithm 1 only, writes jinv.json
  // --hal dynamixel
  std::string hardware = "hal/config/model_o_xm430.yaml";
  HardwareOverrides overrides;
};

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}

double r3(double v) { return std::round(v * 1000) / 1000; }
nlohmann::json summary_mm(const control::Summary& s, bool with_max) {
  nlohmann::json j{{"mean", r3(1e3 * s.mean)}, {"std", r3(1e3 * s.std)}};
  if (with_max) j["max"] = r3(1e3 * s.max);
  return j;
}

control::Path goal_path(const Scenario& s) {
  if (s.path_kind == "text") return control::text_path(s.text, s.height_mm * 1e-3);
  if (s.path_kind == "heart") return control::heart_path(s.width_mm * 1e-3, s.height_mm * 1e-3);
  if (s.path_kind == "star") return control::star_path(s.size_mm * 1e-3, s.tips);
  if (s.path_kind == "brush") return control::brush_path(s.length_mm * 1e-3, s.pitch_mm * 1e-3, s.strokes);
  return control::csv_path(s.csv);
}

// The paper's figures 4 and 5: goal path red, POM path green, in the camera's view (mm).
cv::Mat plot_paths(const control::Path& goal, const std::vector<Eigen::Vector3d>& pom, const std::string& title) {
  const int size = 640, margin = 60;
  cv::Mat img(size, size, CV_8UC3, cv::Scalar(255, 255, 255));
  Eigen::Vector2d lo = goal.front().head<2>(), hi = lo;
  for (const auto& p : goal) lo = lo.cwiseMin(p.head<2>()), hi = hi.cwiseMax(p.head<2>());
  for (const auto& p : pom) lo = lo.cwiseMin(p.head<2>()), hi = hi.cwiseMax(p.head<2>());
  const double span = std::max({hi.x() - lo.x(), hi.y() - lo.y(), 1e-3});
  const double scale = (size - 2 * margin) / span;
  const Eigen::Vector2d centre = (lo + hi) / 2;
  auto px = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector2d q = (p.head<2>() - centre) * scale;
    return cv::Point(static_cast<int>(std::lround((size / 2 + q.x()) * 16)), static_cast<int>(std::lround((size / 2 + q.y()) * 16)));
  };
  auto draw = [&](const std::vector<Eigen::Vector3d>& path, const cv::Scalar& c, int w) {
    std::vector<cv::Point> pts;
    for (const auto& p : path) pts.push_back(px(p));
    if (pts.size() >= 2) cv::polylines(img, pts, false, c, w, cv::LINE_AA, 4);
  };
  draw(goal, cv::Scalar(40, 40, 220), 2);
  draw(pom, cv::Scalar(40, 170, 40), 2);
  // A 1 mm scale bar.
  const int bar = static_cast<int>(std::lround(1e-3 * scale));
  cv::line(img, cv::Point(margin, size - 30), cv::Point(margin + bar, size - 30), cv::Scalar(0, 0, 0), 2);
  cv::putText(img, "1 mm", cv::Point(margin + bar + 8, size - 25), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, title, cv::Point(margin, 30), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "goal", cv::Point(size - 160, 30), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(40, 40, 220), 1, cv::LINE_AA);
  cv::putText(img, "POM", cv::Point(size - 100, 30), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(40, 170, 40), 1, cv::LINE_AA);
  return img;
}

struct Tracked {
  std::optional<Eigen::Vector3d> pom;
  hal::TrackResult result;
  cv::Mat image;
  double stamp = 0;
};

int run_scenario(const RunOptions& o) {
  Scenario sc = load_scenario(o.scenario, o.sets);
  if (o.seed) sc.seed = *o.seed;
  for (const auto& [key, file] : {std::pair{"object", sc.object}, {"hand", sc.hand}, {"prior", sc.prior}})
    if (!std::filesystem::exists(file))
      throw ScenarioError(sc.source + ": " + key + ": no such file '" + file + "'");
  const filter::Prior prior = filter::load_prior(sc.prior);
  if (prior.actuator_count() != 3) throw ScenarioError(sc.source + ": prior: needs 3 actuator rows");
  const control::Path shape = control::resample(goal_path(sc), sc.spacing_mm * 1e-3);
  const std::string out = o.out.empty() ? "runs/" + sc.name + "-" + std::to_string(sc.seed) : o.out;
  std::filesystem::create_directories(out);
  const auto wall0 = std::chrono::steady_clock::now();
  auto say = [&](const std::string& m) {
    if (!o.quiet) std::fprintf(stderr, "%s\n", m.c_str());
  };

  // The backend: the twin, or the physical hand (whose object is described by the same URDF:
  // its tag and POM offset come from there).
  std::unique_ptr<hal::Hand> hand_owner;
  sim::SimHand* sim_hand = nullptr;  // ground truth, tensions and the outside view: twin only
  std::unique_ptr<sim::ObjectModel> real_object;
  if (o.hal == "sim") {
    sim::SimHandSettings hs;
    hs.hand_urdf = sc.hand;
    hs.object_urdf = sc.object;
    hs.image.pixel_noise = sc.pixel_noise;
    hs.image.blur_sigma = sc.blur;
    hs.image.light = sc.light;
    hs.world.servo.counts_per_rev = sc.servo_ticks_per_rev;
    hs.seed = sc.seed;
    hs.control_period = sc.period_s;
    hs.deadband_ticks = sc.deadband_ticks;
    hs.grasp.holding_tension = sc.holding_tension_n;
    hs.goal_range = sc.range_rad + sc.explore_rad;
    auto h = std::make_unique<sim::SimHand>(hs);
    sim_hand = h.get();
    hand_owner = std::move(h);
  } else {
    dynamixel::HandConfig hw = load_hardware(o.hardware, o.overrides);
    if (hw.camera.empty() || hw.camera == "none")
      throw std::invalid_argument(o.hardware + ": camera.source: ijpf run needs the palm camera (not 'none')");
    real_object = std::make_unique<sim::ObjectModel>(sim::load_object_model(sc.object));
    say(sc.name + ": hardware " + o.hardware + " on " + hw.port + " at " + std::to_string(hw.baud) + " baud, camera " + hw.camera);
    hand_owner = std::make_unique<dynamixel::DynamixelHand>(hw, sc.period_s);
    hal::install_stop_signals();
  }
  hal::Hand& hand = *hand_owner;
  say(sc.name + ": configuring the " + hand.name() + " hand" + (sim_hand ? " (grasping " + sc.object + ")" : ""));
  if (hal::Status st = hand.configure(); !st.ok()) {
    if (st.code == hal::Status::Code::kFailed && !sim_hand) throw std::invalid_argument(st.message);
    throw std::runtime_error(st.message);
  }
  if (hal::Status st = hand.activate(); !st.ok()) throw std::runtime_error(st.message);
  const sim::ObjectModel& object = sim_hand ? sim_hand->object() : *real_object;
  if (sc.tag_id >= 0 && sc.tag_id != object.tag_id)
    throw ScenarioError(sc.source + ": pom.tag_id: " + std::to_string(sc.tag_id) + ", but " + sc.object +
                        " carries tag " + std::to_string(object.tag_id));
  if (sc.tag_size_mm > 0 && std::abs(sc.tag_size_mm * 1e-3 - object.tag_size) > 1e-6)
    throw ScenarioError(sc.source + ": pom.tag_size_mm does not match " + sc.object);
  hal::TrackerSettings ts;
  ts.tag_id = object.tag_id;
  ts.tag_size = object.tag_size;
  ts.X_TP = object.X_TP;
  ts.position_only = prior.pose_dims() == 3;  // the estimator and Algorithm 2 use the POM's position only
  const hal::TagTracker tracker(hand.camera(), ts);

  int frames = 0, lost_frames = 0;
  std::vector<double> pose_errors;
  auto sense = [&](hal::HandReading* reading) {
    Tracked t;
    hal::CameraFrame frame;
    if (hal::stop_requested()) throw std::runtime_error(std::string("stopped by ") + hal::stop_signal_name() + ": torque off");
    if (hal::Status st = hand.read(reading, &frame); !st.ok()) throw std::runtime_error(st.message);
    t.result = tracker.track(frame.image);
    t.image = frame.image;
    t.stamp = frame.stamp;
    ++frames;
    if (t.result.ok()) {
      t.pom = t.result.X_CP.translation();
      if (sim_hand) pose_errors.push_back((*t.pom - sim_hand->true_pom_in_camera().translation()).norm());
    } else {
      ++lost_frames;
    }
    return t;
  };

  // Self-identification (Algorithm 1 through the HAL).
  filter::ConvergenceSettings conv;
  conv.epsilon = sc.epsilon;
  std::unique_ptr<filter::Estimator> est;
  filter::Rng rng(sc.seed, 0x6578706c6f7265ULL);
  if (sc.estimator == "posterior") {
    est = std::make_unique<filter::LinearPosterior>(prior, sc.sigma, conv);
  } else {
    filter::ParticleFilterSettings ps;
    ps.particles = sc.particles;
    ps.sigma = sc.sigma;
    ps.convergence = conv;
    if (sc.estimator == "paper") ps.weighting = filter::ParticleFilterSettings::Weighting::kLatestMove;
    est = std::make_unique<filter::ParticleFilter>(prior, ps, filter::Rng(sc.seed, 0x66696c746572ULL));
  }
  hal::HandReading reading;
  Tracked now = sense(&reading);
  Eigen::VectorXd goals = reading.positions;
  const Eigen::VectorXd home = goals;  // exploration stays within +-explore_rad of here
  std::vector<filter::Move> held;
  double filter_seconds = 0;
  int skipped = 0;
  const int settle_periods = static_cast<int>(std::lround(sc.settle_s / sc.period_s));
  auto explore = [&]() -> std::optional<filter::Move> {
    const Eigen::VectorXd before = reading.positions;
    const std::optional<Eigen::Vector3d> p0 = now.pom;
    // Each actuator to a random goal within +-explore_rad of where identification began: moves
    // of up to twice that, and no random walk away from the grasp. A move shorter than
    // min_move_ratio * explore_rad (norm over the actuators) is drawn again: a short move's POM
    // change is mostly tracker noise and tells the estimator little.
    const Eigen::VectorXd from = goals;
    for (int draw = 0; draw < 100; ++draw) {
      for (int a = 0; a < 3; ++a) goals[a] = home[a] + sc.explore_rad * (2 * rng.uniform() - 1);
      if ((goals - from).norm() >= sc.min_move_ratio * sc.explore_rad) break;
    }
    // MOVEHAND of Algorithm 1: the move, then settle_s of holding the same goals, so the POM
    // is sampled once the fingers and the object have come to rest.
    for (int k = 0; k <= settle_periods; ++k)
      if (hal::Status st = hand.write(goals); !st.ok()) throw std::runtime_error(st.message);
    now = sense(&reading);
    if (!p0 || !now.pom) return std::nullopt;
    filter::Move m;
    m.u = reading.positions - before;  // the move the encoders saw
    m.chi_delta = *now.pom - *p0;
    if (prior.pose_dims() == 6) {
      m.chi_delta.conservativeResize(6);
      m.chi_delta.tail(3).setZero();
    }
    return m;
  };
  filter::StepReport last;
  while (est->iterations() < sc.max_iterations && !est->converged()) {
    const std::optional<filter::Move> m = explore();
    if (!m) {
      if (++skipped > 20) throw std::runtime_error("identification: the tag was lost on more than 20 moves");
      continue;
    }
    const auto t0 = std::chrono::steady_clock::now();
    last = est->update(*m);
    filter_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    say("  move " + std::to_string(last.iteration) + ": prediction error " +
        std::to_string(last.prediction_error) + (last.converged ? " (converged)" : ""));
  }
  while (static_cast<int>(held.size()) < sc.held_out && skipped <= 20) {
    if (auto m = explore()) held.push_back(*m);
    else ++skipped;
  }
  const Eigen::MatrixXd jinv = est->estimate();
  {
    std::ostringstream m;
    m << "J^+ estimate (rad per mm):\n" << jinv / 1000;
    say(m.str());
  }
  const double held_error = held.empty() ? NAN : filter::prediction_error(jinv, held);
  say("identified J^+ in " + std::to_string(est->iterations()) + " moves (" +
      (est->converged() ? "converged" : "not converged") + "); held-out prediction error " + std::to_string(held_error));

  if (o.identify_only) {
    hand.deactivate();
    nlohmann::json j;
    j["scenario"] = sc.name;
    j["seed"] = sc.seed;
    j["hal"] = hand.name();
    j["estimator"] = est->name();
    j["iterations"] = est->iterations();
    j["converged"] = est->converged();
    j["prediction_error"] = std::isfinite(held_error) ? nlohmann::json(held_error) : nlohmann::json();
    j["held_out_moves"] = static_cast<int>(held.size());
    j["units"] = "actuator rad per POM m (x, y, z in the camera frame)";
    j["actuators"] = prior.actuators;
    j["jinv"] = matrix_json(jinv);
    j["spread"] = matrix_json(est->spread());
    filter::write_file_atomically(out + "/jinv.json", j.dump(2) + "\n");
    say(out + "/jinv.json written");
    std::cout << nlohmann::json{{"iterations", est->iterations()}, {"converged", est->converged()},
                                {"prediction_error", j["prediction_error"]}}.dump() << std::endl;
    return est->converged() ? 0 : 1;
  }

  // Algorithm 2 along the path, from where identification began.
  goals = home;
  if (hal::Status st = hand.write(goals); !st.ok()) throw std::runtime_error(st.message);
  now = sense(&reading);
  if (!now.pom) throw std::runtime_error("control: the tag is not in view at the start of the path");
  goals = reading.positions;
  // The goal path, absolute, and before it (anchor: centre) the approach from the start to the
  // shape's first point, which the follower follows but the metrics leave out.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  if (sc.anchor == "centre") offset.head<2>() = -control::centre_xy(shape);
  control::Path waypoints, approach;
  for (const auto& p : shape) waypoints.push_back(*now.pom + offset + p);
  if (offset.norm() > 0) {
    approach = control::resample({*now.pom, waypoints.front()}, sc.spacing_mm * 1e-3);
    approach.pop_back();  // the shape's first point
    approach.erase(approach.begin());  // where the POM is
  }
  const int n_approach = static_cast<int>(approach.size());
  control::Path followed = approach;
  followed.insert(followed.end(), waypoints.begin(), waypoints.end());
  control::FollowerSettings fs;
  fs.tolerance = sc.tolerance_mm * 1e-3;
  fs.max_steps_per_waypoint = sc.max_steps_per_waypoint;
  fs.max_actuator_step = sc.max_step_rad;
  fs.grip_floor = sc.grip_floor_nm;
  fs.grip_gain = sc.grip_gain;
  if (fs.grip_floor > 0 && reading.efforts.size() != reading.positions.size())
    throw ScenarioError(sc.source + ": control.grip_floor_nm: the " + hand.name() +
                        " backend reports no actuator loads; set it to 0 to run without the grip guard");
  control::PathFollower follower(jinv, followed, fs);
  control::PathMetrics metrics(waypoints);
  std::unique_ptr<hal::VideoFile> video;
  if (!o.no_video) {
    const hal::CameraIntrinsics& c = hand.camera();
    video = std::make_unique<hal::VideoFile>(out + "/tracking.mp4", 2 * c.width, c.height, 1.0 / sc.period_s);
  }
  std::ostringstream csv;
  csv << "step,time_s,goal_x_mm,goal_y_mm,goal_z_mm,pom_x_mm,pom_y_mm,pom_z_mm,true_x_mm,true_y_mm,true_z_mm,"
         "u_thumb,u_right,u_left,tension_thumb_n,tension_right_n,tension_left_n,status,phase,grip\n";
  std::vector<Eigen::Vector3d> pom_path;
  std::string abort_reason, lost_reason;
  int steps = 0;
  const int max_steps = static_cast<int>(followed.size()) * (sc.max_steps_per_waypoint + 1) + 100;
  while (!follower.done() && steps < max_steps) {
    const control::FollowStep st = follower.step(now.pom, reading.efforts);
    if (!now.pom) {
      if (lost_reason.empty()) say("step " + std::to_string(steps) + ": the tag is lost (" + now.result.reason + "); holding still");
      lost_reason = now.result.reason;
    } else if (!lost_reason.empty()) {
      say("step " + std::to_string(steps) + ": the tag is back");
      lost_reason.clear();
    }
    const bool on_shape = st.waypoint >= n_approach;
    if (now.pom && on_shape) {
      metrics.add_step(st.goal, *now.pom);
      pom_path.push_back(*now.pom);
    }
    const Eigen::Vector3d truth =
        sim_hand ? Eigen::Vector3d(sim_hand->true_pom_in_camera().translation()) : Eigen::Vector3d::Constant(NAN);
    auto tension = [&](int i) { return sim_hand ? sim_hand->world().tendon_tension(i) : NAN; };
    char line[640];
    const Eigen::Vector3d g = 1e3 * st.goal, t = 1e3 * truth;
    const Eigen::Vector3d p = now.pom ? Eigen::Vector3d(1e3 * *now.pom) : Eigen::Vector3d::Constant(NAN);
    std::snprintf(line, sizeof line, "%d,%.3f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f,%.2f,%.2f,%.2f,%s,%s,%d\n",
                  steps, now.stamp, g.x(), g.y(), g.z(), p.x(), p.y(), p.z(), t.x(), t.y(), t.z(), goals[0],
                  goals[1], goals[2], tension(0), tension(1), tension(2),
                  control::to_string(st.status), on_shape ? "path" : "approach", st.grip ? 1 : 0);
    csv << line;
    if (video) {
      cv::Mat palm = now.image.clone();
      hal::draw_tracking_overlay(&palm, hand.camera(), now.result, waypoints, pom_path);
      cv::Mat both;
      // The twin's outside view beside the palm camera; on the real hand the palm view alone,
      // at the same frame size (the other half black).
      cv::hconcat(palm, sim_hand ? sim_hand->render_outside() : cv::Mat::zeros(palm.size(), palm.type()), both);
      video->write(both);
    }
    if (st.status == control::FollowStatus::kTagLost) {
      abort_reason = "the tag stayed lost for " + std::to_string(fs.max_lost_steps) + " steps (" + lost_reason + ")";
      say("stopping: " + abort_reason);
      break;
    }
    if (follower.done()) break;
    // Safety: the POM far from every part of the goal path means the object slipped or fell;
    // goals are kept within the range around the start that the backend allows.
    if (now.pom && control::distance_to_path(followed, *now.pom) > sc.abort_mm * 1e-3) {
      abort_reason = "the POM is " + std::to_string(1e3 * control::distance_to_path(followed, *now.pom)) +
                     " mm from the goal path: the object slipped or fell";
      say("stopping: " + abort_reason);
      break;
    }
    goals += st.du;
    for (int a = 0; a < 3; ++a) goals[a] = std::clamp(goals[a], home[a] - sc.range_rad, home[a] + sc.range_rad);
    if (hal::Status ws = hand.write(goals); !ws.ok()) throw std::runtime_error(ws.message);
    now = sense(&reading);
    ++steps;
  }
  if (video) video->close();
  hand.deactivate();

  // Outputs.
  filter::write_file_atomically(out + "/path.csv", csv.str());
  const cv::Mat plot = plot_paths(waypoints, pom_path, sc.name);
  const std::string png_tmp = out + "/.partial-path.png";
  if (!cv::imwrite(png_tmp, plot)) throw std::runtime_error(out + "/path.png: could not write");
  std::filesystem::rename(png_tmp, out + "/path.png");

  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  std::vector<control::WaypointResult> shape_results;  // the shape's waypoints, not the approach's
  for (const auto& r : follower.results())
    if (r.index >= n_approach) shape_results.push_back(r);
  const int reached = static_cast<int>(
      std::count_if(shape_results.begin(), shape_results.end(), [](const auto& r) { return r.reached; }));
  const control::Summary wp = control::PathMetrics::waypoint_error(shape_results);
  const control::Summary pe = control::summarize(pose_errors);
  nlohmann::json j;
  j["scenario"] = sc.name;
  j["seed"] = sc.seed;
  j["hal"] = hand.name();
  j["identification"] = {{"iterations", est->iterations()},
                         {"converged", est->converged()},
                         {"estimator", est->name()},
                         {"particles", sc.estimator == "posterior" ? 0 : sc.particles},
                         {"filter_hz", filter_seconds > 0 ? std::round(est->iterations() / filter_seconds * 10) / 10 : 0.0},
                         {"prediction_error", std::isfinite(held_error) ? nlohmann::json(r3(held_error)) : nlohmann::json()},
                         {"held_out_moves", static_cast<int>(held.size())}};
  j["stepwise_error_mm"] = {{"x", summary_mm(metrics.stepwise(0), false)},
                            {"y", summary_mm(metrics.stepwise(1), false)},
                            {"z", summary_mm(metrics.stepwise(2), false)}};
  j["waypoint_error_mm"] = {{"mean", r3(1e3 * wp.mean)}, {"std", r3(1e3 * wp.std)}, {"count", wp.count}};
  j["path_error_mm"] = summary_mm(metrics.path_error(), true);
  j["waypoint_spacing_mm"] = sc.spacing_mm;
  j["waypoints_reached"] = reached;
  j["waypoints_total"] = static_cast<int>(waypoints.size());
  j["control_steps"] = steps;
  j["stopped"] = abort_reason.empty() ? nlohmann::json() : nlohmann::json(abort_reason);
  j["wall_time_s"] = std::round(wall * 10) / 10;
  j["sim_time_s"] = std::round(reading.stamp * 10) / 10;
  j["tracking"] = {{"frames", frames}, {"lost_frames", lost_frames},
                   {"pose_error_mm", {{"mean", r3(1e3 * pe.mean)}, {"max", r3(1e3 * pe.max)}}}};
  filter::write_file_atomically(out + "/metrics.json", j.dump(2) + "\n");
  say(out + "/: " + std::to_string(reached) + " of " + std::to_string(waypoints.size()) +
      " waypoints reached, path error " + std::to_string(1e3 * metrics.path_error().mean) + " mm mean");
  std::cout << j.dump() << std::endl;
  return reached == static_cast<int>(waypoints.size()) ? 0 : 1;
}

}  // namespace

void add_run_like(CLI::App& app, Run* run, bool identify_only) {
  CLI::App* c = identify_only
                    ? app.add_subcommand("identify", "Self-identify only (Algorithm 1): writes DIR/jinv.json")
                    : app.add_subcommand("run", "Run a scenario: self-identify, then move the POM along its path");
  auto o = std::make_shared<RunOptions>();
  o->identify_only = identify_only;
  c->add_option("scenario", o->scenario, "Scenario file (YAML)")->required();
  c->add_option("--hal", o->hal, "Backend: sim or dynamixel")->check(CLI::IsMember({"sim", "dynamixel"}))->capture_default_str();
  c->add_option("--out", o->out, "Output folder (default runs/<scenario>-<seed>/)");
  c->add_option("--seed", o->seed, "Seed (overrides the scenario's)");
  c->add_option("--set", o->sets, "Override a scenario key: key=value (e.g. filter.particles=2000)");
  if (!identify_only) c->add_flag("--no-video", o->no_video, "Do not write tracking.mp4");
  c->add_option("--hardware", o->hardware, "--hal dynamixel: the hand's hardware file (servos, bus, camera)")->capture_default_str();
  c->add_option("--port", o->overrides.port, "--hal dynamixel: serial port (overrides the hardware file)");
  c->add_option("--baud", o->overrides.baud, "--hal dynamixel: baud rate (overrides the hardware file)");
  c->add_option("--camera", o->overrides.camera, "--hal dynamixel: camera index, path or URL (overrides the hardware file)");
  c->add_option("--calibration", o->overrides.calibration, "--hal dynamixel: OpenCV calibration file (overrides the hardware file)");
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
