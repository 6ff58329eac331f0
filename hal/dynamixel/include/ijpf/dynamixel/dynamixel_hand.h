// The physical Model O behind hal::Hand: four Dynamixel servos on one serial bus (the
// abduction, held at a fixed angle, and the three finger actuators) and the in-palm USB camera.
// What differs between hands (IDs, directions, open positions, limits, port, camera) is in a
// HandConfig, loaded from a hardware file (scenarios/hardware.h), never in code.
//
// Lifecycle: configure() opens the port, pings every servo, checks its model and reads its
// control table (no motion); activate() writes the operating mode and limits with torque off,
// then turns torque on (the servos hold where they are; the abduction goes to its angle);
// deactivate() turns torque off, also from the destructor, so any exit path leaves the hand
// limp. Each read() is one SyncRead of the present positions, each write() one SyncWrite of
// goals, clamped to the configured range. A hardware error (overload, overheating, input
// voltage) turns torque off on every servo and latches: write() refuses until deactivate().
//
// A live camera (a device index or a URL) is read by a thread of its own, as fast as it sends:
// read() takes the newest frame that it has not given before (waiting for one up to
// camera_timeout), stamped when it arrived, so a controller slower than the camera never works
// on frames queued in a driver's or a socket's buffer. A video file or an image sequence is read
// one frame per read().
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "ijpf/dynamixel/bus.h"
#include "ijpf/dynamixel/control_table.h"
#include "ijpf/hal/camera.h"
#include "ijpf/hal/hand.h"

namespace cv {
class VideoCapture;
}

namespace ijpf::dynamixel {

struct FingerServo {
  std::string name;        // thumb, right, left: for messages
  int id = 0;
  int direction = 1;       // +1: counts grow as the finger closes; -1: they shrink
  int open_count = 0;      // encoder count at u = 0 (finger open, tendon just taut)
  double max_rad = 0;      // u is clamped to [0, max_rad]
};

struct HandConfig {
  std::string source;              // the file it came from, for messages
  std::string servo_model = "XM430-W350";  // or MX-28, RX-28
  std::string port;                // /dev/ttyUSB0, a udev link, or the emulator's pty
  int baud = 57600;
  BusSettings bus;
  // The abduction servo, held at hold_deg (0 = lateral pinch, 90 = fingers facing the thumb).
  int abduction_id = 1;
  int abduction_direction = 1;
  int abduction_zero_count = 0;
  double abduction_hold_deg = 45;
  std::vector<FingerServo> fingers;  // the actuator vector u, in this order
  // XM430: Current Limit and Goal Current (mA); MX-28: Torque Limit as a fraction of maximum.
  double current_limit_ma = 0;
  double torque_limit = 0;
  double profile_velocity_rpm = 0;  // 0: as fast as the servo goes
  std::string camera;               // device index, path or URL; "" or "none": no camera
  std::string calibration;          // OpenCV calibration file (required with a camera)
  int camera_width = 640, camera_height = 480;
  // The camera's frame rate (frames/s): a live camera's frames further apart than 1.5 periods
  // count as late or missing.
  double camera_fps = 30;
  // Where the USB adapter's latency timer is read (configure() refuses a timer that the reply
  // timeout cannot cover).
  std::string sysfs_root = "/sys";

  // Throws std::invalid_argument naming the file and the field.
  void validate() const;
};

// Counts <-> actuator rad for one finger: u = direction * (count - open_count) * 2 pi / counts.
double counts_to_rad(const FingerServo& f, std::int64_t count, double counts_per_rev);
std::int64_t rad_to_counts(const FingerServo& f, double u, double counts_per_rev);

class DynamixelHand : public hal::Hand {
 public:
  // control_period: write() sends the goals and returns that long after (the servos' time to
  // move, as the twin's write() advances one simulated period); 0 for no wait.
  DynamixelHand(HandConfig config, double control_period);
  ~DynamixelHand() override;

  std::string name() const override { return "dynamixel"; }
  int actuators() const override { return static_cast<int>(config_.fingers.size()); }
  const hal::CameraIntrinsics& camera() const override { return intrinsics_; }

  hal::Status configure() override;
  hal::Status activate() override;
  hal::Status deactivate() override;
  hal::Status read(hal::HandReading* reading, hal::CameraFrame* frame) override;
  hal::Status write(const Eigen::VectorXd& goals) override;

  std::vector<std::pair<std::string, double>> counters() const override;

  // Bus statistics (faults seen, retried, surfaced).
  const BusCounters& bus_counters() const;
  // How long read() waits for a live camera's next frame before it reports the camera lost.
  static constexpr double kCameraTimeout = 1.0;  // s
  const HandConfig& config() const { return config_; }
  bool torque_on() const { return active_; }

 private:
  hal::Status fail_hardware(const hal::Status& st);
  hal::Status fail(const hal::Status& st);
  std::vector<std::uint8_t> all_ids() const;
  std::string servo_name(int id) const;
  double now() const;
  void start_grabber();
  void stop_grabber();
  void grab_loop();
  hal::Status read_frame(hal::CameraFrame* frame);
  hal::Status check_size(const cv::Mat& img) const;

  HandConfig config_;
  const ServoModel* model_ = nullptr;
  double control_period_;
  hal::CameraIntrinsics intrinsics_;
  std::unique_ptr<SerialPort> port_;
  std::unique_ptr<Bus> bus_;
  std::unique_ptr<cv::VideoCapture> capture_;
  bool configured_ = false, active_ = false;
  hal::Status latched_;  // a hardware error: no motion until deactivate()
  std::chrono::steady_clock::time_point t0_;

  // The live camera's grabber: the newest frame, its arrival (now()) and sequence number.
  std::thread grabber_;
  std::atomic<bool> grabbing_{false};
  mutable std::mutex frame_mutex_;
  std::condition_variable frame_ready_;
  cv::Mat latest_;
  double latest_arrival_ = 0;
  std::uint64_t latest_seq_ = 0, used_seq_ = 0;
  bool camera_ended_ = false;
  // Timing and fault counts for counters().
  struct Stats {
    std::uint64_t frames_received = 0, frames_used = 0, frames_skipped = 0, camera_gaps = 0;
    double frame_age_sum = 0, frame_age_max = 0;
    std::uint64_t reads = 0;
    double read_sum = 0, read_max = 0;        // s, the SyncRead of the feedback
    double period_sum = 0, period_max = 0;    // s, from one write() to the next
    std::uint64_t periods = 0;
    double last_write = -1;
    double last_wake = -1, lead = -1;  // s: write()'s last wake-up; the caller's time from it to the next write()
  };
  Stats stats_;  // camera fields under frame_mutex_
};

}  // namespace ijpf::dynamixel
