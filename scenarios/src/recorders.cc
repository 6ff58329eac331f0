#include "ijpf/scenarios/recorders.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "ijpf/filter/io.h"
#include "ijpf/hal/video.h"

namespace ijpf::scenarios {
namespace {

double r3(double v) { return std::round(v * 1000) / 1000; }

// mm, rounded to a micrometre; null where nothing was counted (not 0, which would read as perfect).
nlohmann::json summary_mm(const control::Summary& s, bool with_max) {
  auto v = [&](double m) { return s.count ? nlohmann::json(r3(1e3 * m)) : nlohmann::json(); };
  nlohmann::json j{{"mean", v(s.mean)}, {"std", v(s.std)}};
  if (with_max) j["max"] = v(s.max);
  return j;
}

nlohmann::json matrix_json(const Eigen::MatrixXd& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < m.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (int j = 0; j < m.cols(); ++j) row.push_back(m(i, j));
    rows.push_back(row);
  }
  return rows;
}

double now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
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

}  // namespace

// Progress.

void ProgressPrinter::say(const std::string& line) const { std::fprintf(out_, "%s\n", line.c_str()); }

void ProgressPrinter::on_explore(const ExploreRecord& r) {
  if (r.held_out || !r.move) return;
  if (r.report.status != filter::Status::kOk) {
    say("  move " + std::to_string(r.index) + ": the estimator could not use it (" + filter::to_string(r.report.status) + ")");
    return;
  }
  if (r.reidentification > 0 && r.report.iteration == 1)
    say("re-identification " + std::to_string(r.reidentification) + ": the J^+ in use no longer predicts the steps; holding the path");
  say(std::string(r.reidentification > 0 ? "  re-identification move " : "  move ") + std::to_string(r.report.iteration) + ": prediction error " +
      std::to_string(r.report.prediction_error) + (r.report.converged ? " (converged)" : ""));
}

void ProgressPrinter::on_reidentified(const Reidentified& r) {
  if (!r.converged) return;  // on_identified said so
  std::ostringstream m;
  m.precision(3);
  m << "  on the window's steps the new J^+ predicts with error " << r.error_new << ", the one in use " << r.error_in_use
    << (r.adopted ? "; the path goes on with the new J^+" : "; the path goes on with the J^+ it had");
  say(m.str());
}

void ProgressPrinter::on_identified(const Identification& id) {
  if (id.reidentification > 0 && id.outcome.status == StageStatus::kTagLost) {
    say(id.outcome.message + "; the path goes on with the J^+ it had");
    return;
  }
  if (!id.outcome.ok()) return;  // the run says why it stopped
  if (id.reidentification > 0) {
    say("re-identification " + std::to_string(id.reidentification) + ": " + std::to_string(id.iterations) + " moves, " +
        (id.converged ? "converged" : "not converged; the path goes on with the J^+ it had"));
    return;
  }
  std::ostringstream m;
  m << "J^+ estimate (rad per mm):\n" << id.jinv / 1000;
  say(m.str());
  say("identified J^+ in " + std::to_string(id.iterations) + " moves (" + (id.converged ? "converged" : "not converged") +
      "); held-out prediction error " + std::to_string(id.held_out_error));
}

void ProgressPrinter::on_tag(const StepRecord& r) {
  if (!r.sample->pom) {
    if (lost_reason_.empty())
      say("step " + std::to_string(r.step) + ": the tag is lost (" + r.sample->track.reason + "); holding still");
    lost_reason_ = r.sample->track.reason;
  } else if (!lost_reason_.empty()) {
    say("step " + std::to_string(r.step) + ": the tag is back");
    lost_reason_.clear();
  }
}

void ProgressPrinter::on_path_start(const PathPlan& plan) {
  total_ = static_cast<int>(plan.waypoints.size());
  approach_ = plan.approach;
  last_ = std::chrono::steady_clock::now();
  say("path: " + std::to_string(total_) + " waypoints" +
      (approach_ ? " after an approach of " + std::to_string(approach_) : std::string()));
}

void ProgressPrinter::on_step(const StepRecord& r) {
  on_tag(r);
  // Waypoints done, every few seconds at most.
  const auto now = std::chrono::steady_clock::now();
  if (std::chrono::duration<double>(now - last_).count() < period_s_) return;
  last_ = now;
  const int done = std::max(0, r.follow->waypoint - approach_);
  say("  path: " + std::to_string(done) + " of " + std::to_string(total_) + " waypoints, step " + std::to_string(r.step));
}

void ProgressPrinter::on_path_end(const FollowResult& r) {
  if (!r.stopped.empty()) say("stopping: " + r.stopped);
}

// path.csv.

const char* PathCsvRecorder::header() {
  return "step,time_s,goal_x_mm,goal_y_mm,goal_z_mm,pom_x_mm,pom_y_mm,pom_z_mm,true_x_mm,true_y_mm,true_z_mm,"
         "u_thumb,u_right,u_left,tension_thumb_n,tension_right_n,tension_left_n,status,phase,grip,prediction_error,"
         "reidentifications\n";
}

void PathCsvRecorder::on_step(const StepRecord& r) {
  const Sample& now = *r.sample;
  const control::FollowStep& st = *r.follow;
  const Eigen::VectorXd& goals = *r.goals;
  const Eigen::Vector3d truth = truth_ ? truth_->pom_in_camera() : Eigen::Vector3d::Constant(NAN);
  const Eigen::VectorXd tension = truth_ ? truth_->tendon_tensions() : Eigen::VectorXd::Constant(goals.size(), NAN);
  const Eigen::Vector3d g = 1e3 * st.goal, t = 1e3 * truth;
  const Eigen::Vector3d p = now.pom ? Eigen::Vector3d(1e3 * *now.pom) : Eigen::Vector3d::Constant(NAN);
  char line[700];
  std::snprintf(line, sizeof line, "%d,%.3f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.5f,%.5f,%.5f,%.2f,%.2f,%.2f,%s,%s,%d,%.4f,%d\n",
                r.step, now.frame.stamp, g.x(), g.y(), g.z(), p.x(), p.y(), p.z(), t.x(), t.y(), t.z(), goals[0],
                goals[1], goals[2], tension[0], tension[1], tension[2], control::to_string(st.status),
                r.on_shape ? "path" : "approach", st.grip ? 1 : 0, r.prediction_error, r.reidentifications);
  text_ += line;
}

void PathCsvRecorder::on_path_end(const FollowResult&) { filter::write_file_atomically(path_, header() + text_); }

// tracking.mp4.

VideoRecorder::VideoRecorder(const std::string& path, const hal::CameraIntrinsics& camera, double fps, GroundTruth* truth)
    : path_(path), camera_(camera), fps_(fps), truth_(truth) {}
VideoRecorder::~VideoRecorder() = default;

void VideoRecorder::on_path_start(const PathPlan& plan) {
  goal_ = plan.waypoints;
  video_ = std::make_unique<hal::VideoFile>(path_, 2 * camera_.width, camera_.height, fps_);
}

void VideoRecorder::on_step(const StepRecord& r) {
  if (!video_) return;
  if (r.sample->pom && r.on_shape) pom_.push_back(*r.sample->pom);
  cv::Mat palm = r.sample->frame.image.clone();
  hal::draw_tracking_overlay(&palm, camera_, r.sample->track, goal_, pom_);
  // The twin's outside view beside the palm camera; on the real hand the palm view alone, at
  // the same frame size (the other half black).
  cv::Mat both;
  cv::hconcat(palm, truth_ ? truth_->outside_view() : cv::Mat::zeros(palm.size(), palm.type()), both);
  video_->write(both);
}

void VideoRecorder::on_path_end(const FollowResult&) {
  if (video_) video_->close();
}

// path.png.

void PathPlotRecorder::on_step(const StepRecord& r) {
  if (r.sample->pom && r.on_shape) pom_.push_back(*r.sample->pom);
}

void PathPlotRecorder::on_path_end(const FollowResult&) {
  if (goal_.empty()) return;
  const cv::Mat plot = plot_paths(goal_, pom_, title_);
  const std::string tmp = (std::filesystem::path(path_).parent_path() / ".partial-path.png").string();
  if (!cv::imwrite(tmp, plot)) throw std::runtime_error(path_ + ": could not write");
  std::filesystem::rename(tmp, path_);
}

// metrics.json.

MetricsRecorder::MetricsRecorder(std::string path, RunInfo info, const GroundTruth* truth)
    : path_(std::move(path)), info_(std::move(info)), truth_(truth), start_(now_s()), waypoints_(info_.waypoints_total) {}

void MetricsRecorder::on_sample(const Sample& s) {
  // The step-result reading: the goal the last step aimed at against the POM after it.
  if (aimed_ && s.pom) metrics_->add_step_result(*aimed_, *s.pom);
  aimed_.reset();
  ++frames_;
  windowed_frames_ += s.windowed;
  window_misses_ += s.window_missed;
  if (s.pom) {
    if (truth_) pose_errors_.push_back((*s.pom - truth_->pom_in_camera()).norm());
  } else {
    ++lost_frames_;
  }
  stamp_ = s.reading.stamp;
}

void MetricsRecorder::on_identified(const Identification& id) {
  if (id.reidentification > 0) return;  // the path's re-identifications are in on_path_end's result
  identification_ = {{"iterations", id.iterations},
                     {"converged", id.converged},
                     {"estimator", id.estimator},
                     {"particles", info_.particles},
                     {"filter_hz", id.filter_seconds > 0 ? std::round(id.iterations / id.filter_seconds * 10) / 10 : 0.0},
                     {"prediction_error", std::isfinite(id.held_out_error) ? nlohmann::json(r3(id.held_out_error)) : nlohmann::json()},
                     {"held_out_moves", static_cast<int>(id.held.size())},
                     {"rejected_moves", id.rejected_moves}};
}

void MetricsRecorder::on_path_start(const PathPlan& plan) {
  metrics_ = std::make_unique<control::PathMetrics>(plan.waypoints);
  waypoints_ = static_cast<int>(plan.waypoints.size());
  defining_ = plan.defining;
}

void MetricsRecorder::on_step(const StepRecord& r) {
  if (!metrics_ || !r.on_shape) return;
  if (r.sample->pom) metrics_->add_step(r.follow->goal, *r.sample->pom);  // the lag reading
  // A step that moves aims at its goal; one holding still for the tag does not.
  const control::FollowStatus st = r.follow->status;
  if (r.applied && (st == control::FollowStatus::kMoving || st == control::FollowStatus::kReached)) aimed_ = r.follow->goal;
}

double MetricsRecorder::path_error_mean_mm() const { return metrics_ ? 1e3 * metrics_->path_error().mean : NAN; }

void MetricsRecorder::on_path_end(const FollowResult& r) {
  if (!metrics_) metrics_ = std::make_unique<control::PathMetrics>(control::Path{});
  const int reached = static_cast<int>(std::count_if(r.results.begin(), r.results.end(), [](const auto& w) { return w.reached; }));
  const int xy_only = static_cast<int>(std::count_if(r.results.begin(), r.results.end(), [](const auto& w) { return w.xy_only; }));
  const control::Summary wp_all = control::PathMetrics::waypoint_error(r.results);
  const control::Summary wp = control::PathMetrics::waypoint_error(r.results, defining_);
  auto axes = [&](auto reading) {
    nlohmann::json a = {{"x", summary_mm((metrics_.get()->*reading)(0), false)},
                        {"y", summary_mm((metrics_.get()->*reading)(1), false)},
                        {"z", summary_mm((metrics_.get()->*reading)(2), false)}};
    a["steps"] = (metrics_.get()->*reading)(0).count;
    return a;
  };
  auto errors = [](const control::Summary& w) {
    return nlohmann::json{{"mean", w.count ? nlohmann::json(r3(1e3 * w.mean)) : nlohmann::json()},
                          {"std", w.count ? nlohmann::json(r3(1e3 * w.std)) : nlohmann::json()},
                          {"count", w.count}};
  };
  const control::Summary pe = control::summarize(pose_errors_);
  nlohmann::json& j = json_;
  j = nlohmann::json::object();
  j["scenario"] = info_.scenario;
  j["seed"] = info_.seed;
  j["hal"] = info_.hal;
  j["grasp"] = info_.grasp;
  j["identification"] = identification_;
  // Table II's stepwise error in both readings; x, y, z at the top are the lag reading (the
  // design doc's fields).
  const nlohmann::json lag = axes(&control::PathMetrics::lag);
  j["stepwise_error_mm"] = {{"x", lag["x"]}, {"y", lag["y"]}, {"z", lag["z"]},
                            {"lag", lag}, {"step_result", axes(&control::PathMetrics::step_result)}};
  // Section IV-D at the shape's defining points (its segment ends), and over every waypoint.
  j["waypoint_error_mm"] = errors(wp);
  j["resampled_waypoint_error_mm"] = errors(wp_all);
  j["path_error_mm"] = summary_mm(metrics_->path_error(), true);
  j["waypoint_spacing_mm"] = info_.waypoint_spacing_mm;
  j["waypoints_reached"] = reached;
  j["waypoints_reached_3d"] = reached - xy_only;
  j["waypoints_reached_xy_only"] = xy_only;
  j["waypoints_total"] = waypoints_;
  j["control_steps"] = r.steps;
  if (info_.events) j["events"] = *info_.events;
  if (!r.online.empty())
    j["online"] = {{"estimator", r.online}, {"updates", r.online_updates}, {"skipped", r.online_skipped},
                   {"rejected", r.online_rejected}};
  if (r.reidentify) {
    nlohmann::json events = nlohmann::json::array();
    for (const Reidentified& e : r.reidentifications)
      events.push_back({{"step", e.step}, {"waypoint", e.waypoint}, {"prediction_error", r3(e.prediction_error)},
                        {"moves", e.moves}, {"converged", e.converged}, {"tag_lost", e.tag_lost},
                        {"error_in_use", r3(e.error_in_use)}, {"error_new", r3(e.error_new)}, {"adopted", e.adopted},
                        {"jinv_change", r3(e.jinv_change)}});
    j["reidentifications"] = {{"count", static_cast<int>(r.reidentifications.size())}, {"events", events}};
  }
  j["stopped"] = r.stopped.empty() ? nlohmann::json() : nlohmann::json(r.stopped);
  j["wall_time_s"] = std::round((now_s() - start_) * 10) / 10;
  j["sim_time_s"] = std::round(stamp_ * 10) / 10;
  // The backend's own counts (bus faults, camera gaps, latencies): what the hardware did.
  if (info_.hand) {
    nlohmann::json c = nlohmann::json::object();
    for (const auto& [name, value] : info_.hand->counters()) c[name] = value;
    if (!c.empty()) j["hal_counters"] = c;
  }
  j["tracking"] = {{"frames", frames_}, {"lost_frames", lost_frames_},
                   {"pose_error_mm", {{"mean", summary_mm(pe, true)["mean"]}, {"max", summary_mm(pe, true)["max"]}}},
                   // Frames read as the tracker's window only, and those whose window missed the tag
                   // (read again whole): the camera's readout, not the tracking's quality.
                   {"windowed_frames", windowed_frames_}, {"window_misses", window_misses_}};
  all_reached_ = waypoints_ > 0 && reached == waypoints_;
  filter::write_file_atomically(path_, j.dump(2) + "\n");
}

// jinv.json.

void JinvRecorder::on_identified(const Identification& id) {
  nlohmann::json j;
  const nlohmann::json error = std::isfinite(id.held_out_error) ? nlohmann::json(id.held_out_error) : nlohmann::json();
  j["scenario"] = info_.scenario;
  j["seed"] = info_.seed;
  j["hal"] = info_.hal;
  j["grasp"] = info_.grasp;
  j["estimator"] = id.estimator;
  j["iterations"] = id.iterations;
  j["converged"] = id.converged;
  j["rejected_moves"] = id.rejected_moves;
  j["stopped"] = id.outcome.ok() ? nlohmann::json() : nlohmann::json(stopped_text(id.outcome));
  j["prediction_error"] = error;
  j["held_out_moves"] = static_cast<int>(id.held.size());
  j["units"] = "actuator rad per POM m (x, y, z in the camera frame)";
  j["actuators"] = actuators_;
  j["jinv"] = matrix_json(id.jinv);
  j["spread"] = matrix_json(id.spread);
  filter::write_file_atomically(path_, j.dump(2) + "\n");
  line_ = {{"iterations", id.iterations}, {"converged", id.converged}, {"prediction_error", error}};
}

}  // namespace ijpf::scenarios
