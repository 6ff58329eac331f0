// Recorders: observers of the experiment loop that write a run's outputs (../shared/design.md):
// path.csv, tracking.mp4, path.png, metrics.json, jinv.json, and the progress a person reads
// on stderr. Each writes its file when the stage it records ends, through a temporary file and
// a rename, so a folder holds whole files only.
#pragma once

#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ijpf/control/metrics.h"
#include "ijpf/hal/camera.h"
#include "ijpf/scenarios/backend.h"
#include "ijpf/scenarios/loop.h"

namespace ijpf::hal {
class VideoFile;
}

namespace ijpf::scenarios {

// Progress for a person: each identification move, the estimate, the path's waypoints done
// (a line every `period_s` at most), tag losses and the stop reason.
class ProgressPrinter : public Observer {
 public:
  explicit ProgressPrinter(std::FILE* out, double period_s = 5.0) : out_(out), period_s_(period_s) {}
  void on_explore(const ExploreRecord& r) override;
  void on_identified(const Identification& id) override;
  void on_reidentified(const Reidentified& r) override;
  void on_path_start(const PathPlan& plan) override;
  void on_step(const StepRecord& r) override;
  void on_path_end(const FollowResult& r) override;

 private:
  void say(const std::string& line) const;
  void on_tag(const StepRecord& r);
  std::FILE* out_;
  double period_s_;
  std::string lost_reason_;
  int total_ = 0, approach_ = 0;
  std::chrono::steady_clock::time_point last_;
};

// path.csv: one line per control step (time, goal, tracked and true POM in mm, actuator goals,
// tendon tensions on the twin, the follower's status, the phase and the grip guard).
class PathCsvRecorder : public Observer {
 public:
  PathCsvRecorder(std::string path, const GroundTruth* truth) : path_(std::move(path)), truth_(truth) {}
  void on_step(const StepRecord& r) override;
  void on_path_end(const FollowResult&) override;
  static const char* header();

 private:
  std::string path_;
  const GroundTruth* truth_;
  std::string text_;
};

// tracking.mp4: the palm camera's view with the tag outline, the goal path and the POM's path,
// beside the twin's outside view (black on real hardware), one frame per control step.
class VideoRecorder : public Observer {
 public:
  // The file opens when the path starts (so a run that stops before writes none); that throws
  // std::runtime_error naming the path when no video writer opens.
  VideoRecorder(const std::string& path, const hal::CameraIntrinsics& camera, double fps, GroundTruth* truth);
  ~VideoRecorder() override;
  void on_path_start(const PathPlan& plan) override;
  void on_step(const StepRecord& r) override;
  void on_path_end(const FollowResult&) override;

 private:
  std::string path_;
  const hal::CameraIntrinsics camera_;
  double fps_;
  GroundTruth* truth_;
  std::unique_ptr<hal::VideoFile> video_;
  control::Path goal_;
  std::vector<Eigen::Vector3d> pom_;
};

// path.png: the goal path red and the POM's path green in the camera's view, as the paper's
// figures 4 and 5, with a 1 mm scale bar.
class PathPlotRecorder : public Observer {
 public:
  PathPlotRecorder(std::string path, std::string title) : path_(std::move(path)), title_(std::move(title)) {}
  void on_path_start(const PathPlan& plan) override { goal_ = plan.waypoints; }
  void on_step(const StepRecord& r) override;
  void on_path_end(const FollowResult&) override;

 private:
  std::string path_, title_;
  control::Path goal_;
  std::vector<Eigen::Vector3d> pom_;
};

// What metrics.json says about the run beside what the loop measures.
struct RunInfo {
  std::string scenario;
  std::uint64_t seed = 0;
  std::string hal;
  int particles = 0;            // 0 for an estimator without particles
  double waypoint_spacing_mm = 0;
  int waypoints_total = 0;      // the shape's (also when the path never starts)
  nlohmann::json grasp;         // what the seed drew for the twin's grasp (to_json(GraspDraw)); null on hardware
  const hal::Hand* hand = nullptr;  // its counters() go into metrics.json's hal_counters
  // The scenario's grasp events as they were applied (kind, at_s, applied_s), for
  // metrics.json's `events`; null when the scenario has none.
  const nlohmann::json* events = nullptr;
};

// metrics.json (the design doc's schema, docs/scenarios.md): identification, the stepwise,
// waypoint and path errors, waypoints reached, steps, times, tracking. Written when the path
// ends; summary() is the same object.
class MetricsRecorder : public Observer {
 public:
  MetricsRecorder(std::string path, RunInfo info, const GroundTruth* truth);
  void on_sample(const Sample& s) override;
  void on_identified(const Identification& id) override;
  void on_path_start(const PathPlan& plan) override;
  void on_step(const StepRecord& r) override;
  void on_path_end(const FollowResult& r) override;
  const nlohmann::json& summary() const { return json_; }
  bool all_reached() const { return all_reached_; }
  double path_error_mean_mm() const;  // unrounded

 private:
  std::string path_;
  RunInfo info_;
  const GroundTruth* truth_;
  double start_;  // steady clock, s
  int frames_ = 0, lost_frames_ = 0, windowed_frames_ = 0, window_misses_ = 0;
  std::vector<double> pose_errors_;
  double stamp_ = 0;
  nlohmann::json identification_;
  std::unique_ptr<control::PathMetrics> metrics_;
  int waypoints_ = 0;
  std::vector<int> defining_;
  std::optional<Eigen::Vector3d> aimed_;  // the goal of the step just sent, until the next sample
  nlohmann::json json_;
  bool all_reached_ = false;
};

// jinv.json (`ijpf identify`): the estimate, its spread and how it was reached.
class JinvRecorder : public Observer {
 public:
  JinvRecorder(std::string path, RunInfo info, std::vector<std::string> actuators)
      : path_(std::move(path)), info_(std::move(info)), actuators_(std::move(actuators)) {}
  void on_identified(const Identification& id) override;
  const nlohmann::json& summary() const { return line_; }

 private:
  std::string path_;
  RunInfo info_;
  std::vector<std::string> actuators_;
  nlohmann::json line_;
};

}  // namespace ijpf::scenarios
