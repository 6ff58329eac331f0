// A scripted hand for the stages' unit tests (no Bullet, no rendering): a linear hand-object
// system chi = chi0 + J (u - u0) with a known J, whose POM a scripted tracker reports, with
// tag losses and a slip when the script says. Every goal is reached within the control period.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <set>

#include "ijpf/hal/hand.h"
#include "ijpf/hal/tracker.h"

namespace ijpf::testing {

class FakeHand : public hal::Hand {
 public:
  FakeHand() {
    J << 0.016, -0.004, 0.002,  // m per rad; rows x, y, z of the camera frame
        0.003, 0.012, -0.005,   // columns thumb, right, left
        -0.002, 0.004, 0.010;
    camera_.width = 64, camera_.height = 48, camera_.fx = camera_.fy = 50, camera_.cx = 31.5, camera_.cy = 23.5;
  }

  // The system.
  Eigen::Matrix3d J;
  Eigen::Vector3d u0 = Eigen::Vector3d(0.4, 0.38, 0.38);       // servo rad at the grasp
  Eigen::Vector3d chi0 = Eigen::Vector3d(0.001, -0.002, 0.08);  // m, the POM there
  Eigen::Vector3d slip = Eigen::Vector3d::Zero();  // added to the POM from read `slip_at_read` on
  int slip_at_read = -1;
  // Actuator loads (N m) as the servos report them; empty: a backend that reports none. Or a
  // rule by read (0-based).
  Eigen::VectorXd efforts = Eigen::Vector3d::Constant(0.5);
  std::function<Eigen::VectorXd(int)> efforts_at;
  // The script: reads (0-based) on which the tracker does not find the tag.
  std::set<int> lost_reads;
  std::function<bool(int)> lost_if;  // or a rule

  // A camera that reads out windows (the twin does): request_region is honoured on the next
  // read; `window_misses` are the reads (0-based) whose window the tag has left.
  bool reads_windows = false;
  std::set<int> window_misses;

  // What happened.
  std::vector<cv::Rect> frame_regions;  // each read's frame: the window read, or empty (whole)
  std::vector<Eigen::Vector3d> writes;  // every goal written
  std::vector<int> writes_before_read;  // how many writes came before each read
  int reads = 0;

  Eigen::Vector3d u = u0;
  Eigen::Vector3d pom() const { return chi0 + J * (u - u0) + (slip_at_read >= 0 && reads > slip_at_read ? slip : Eigen::Vector3d::Zero()); }
  bool tag_visible() const { return !lost_reads.count(reads - 1) && !(lost_if && lost_if(reads - 1)); }

  std::string name() const override { return "fake"; }
  int actuators() const override { return 3; }
  const hal::CameraIntrinsics& camera() const override { return camera_; }
  hal::Status configure() override { return {}; }
  hal::Status activate() override {
    active_ = true;
    return {};
  }
  hal::Status deactivate() override {
    active_ = false;
    return {};
  }
  hal::Status read(hal::HandReading* r, hal::CameraFrame* frame) override {
    writes_before_read.push_back(static_cast<int>(writes.size()));
    ++reads;
    if (r) {
      r->positions = u;
      r->efforts = efforts_at ? efforts_at(reads - 1) : efforts;
      r->stamp = 0.1 * reads;
    }
    if (frame) {
      frame->image = cv::Mat(camera_.height, camera_.width, CV_8UC3, cv::Scalar(0, 0, 0));
      frame->stamp = 0.1 * reads;
      frame->region = reads_windows ? region_ : cv::Rect();
      frame_regions.push_back(frame->region);
    }
    region_ = cv::Rect();
    return {};
  }
  void request_region(const cv::Rect& region) override { region_ = region; }
  hal::Status write(const Eigen::VectorXd& goals) override {
    if (!active_) return hal::Status::Error(hal::Status::Code::kNotActive, "fake: write while not active");
    writes.push_back(goals);
    u = goals;
    return {};
  }

 private:
  hal::CameraIntrinsics camera_;
  bool active_ = false;
  cv::Rect region_;
};

// Reports the fake hand's POM, or the tag lost where the script says.
class FakeTracker : public hal::PomTracker {
 public:
  explicit FakeTracker(const FakeHand& hand) : hand_(hand) {}
  hal::TrackResult track(const cv::Mat&) const override {
    hal::TrackResult r;
    if (!hand_.tag_visible()) {
      r.status = hal::TrackStatus::kLost;
      r.reason = "scripted loss";
      return r;
    }
    r.status = hal::TrackStatus::kOk;
    r.has_corners = true;
    r.X_CP.translation() = hand_.pom();
    r.X_CT = r.X_CP;
    return r;
  }
  // The tag where the script has it, and lost in a window it has left (window_misses).
  hal::TrackResult track_window(const cv::Mat& image, const cv::Rect& window) const override {
    ++windows_tracked;
    if (hand_.window_misses.count(hand_.reads - 1)) {
      hal::TrackResult r;
      r.status = hal::TrackStatus::kLost;
      r.reason = "scripted: not in the window " + std::to_string(window.width) + " x " + std::to_string(window.height);
      return r;
    }
    return track(image);
  }
  // A fixed window: a tag tracker's box around its last find.
  cv::Rect search_region() const override { return window; }
  cv::Rect window = cv::Rect(8, 6, 24, 18);
  mutable int windows_tracked = 0;

 private:
  const FakeHand& hand_;
};

}  // namespace ijpf::testing
