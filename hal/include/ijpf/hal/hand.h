// The hand as the filter loop and the controller see it, in the manner of ros2_control's
// hardware interface: configure, activate, deactivate; read (actuator positions and a camera
// frame, timestamped), write (actuator goals). Every call returns a Status; nothing throws for
// what the hardware does. The backends (the twin in sim/, the Dynamixel bus in hal/) implement
// it; `--hal sim|dynamixel` picks one at run time.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <string>
#include <utility>
#include <vector>

#include "ijpf/hal/camera.h"

namespace ijpf::hal {

struct Status {
  enum class Code {
    kOk,
    kNotConfigured,  // a call out of lifecycle order
    kNotActive,
    kBadInput,       // a goal with NaN or the wrong size
    kFailed,         // the backend could not do it (no grasp, no port, no servo)
    kTimeout,        // a device did not answer in time
    kHardwareError,  // a device reported a fault (overload, overheating, voltage)
  };
  Code code = Code::kOk;
  std::string message;  // what and which: one line for a person
  bool ok() const { return code == Code::kOk; }
  static Status Ok() { return {}; }
  static Status Error(Code c, std::string m) { return {c, std::move(m)}; }
};
const char* to_string(Status::Code c);

struct HandReading {
  Eigen::VectorXd positions;  // finger actuators, servo rad, as the encoders report them
  // The load on each finger actuator as the servo reports it: output torque (N m), positive
  // when the tendon pulls against the servo. Empty where the backend cannot measure it.
  Eigen::VectorXd efforts;
  double stamp = 0.0;         // s, the backend's clock (simulated time for the twin)
};

struct CameraFrame {
  cv::Mat image;       // BGR
  double stamp = 0.0;  // s, same clock as the reading
  // The window of the image that was read out (px), where the backend was asked for one and
  // could read a window only (Hand::request_region); the pixels outside it are black, not seen.
  // Empty: the whole image was read.
  cv::Rect region;
};

class Hand {
 public:
  virtual ~Hand() = default;
  virtual std::string name() const = 0;
  // Number of finger actuators (the abduction is held by the backend, not commanded here).
  virtual int actuators() const = 0;
  virtual const CameraIntrinsics& camera() const = 0;

  virtual Status configure() = 0;   // find the hardware, read its settings; no motion
  virtual Status activate() = 0;    // torque on, hold the present position
  virtual Status deactivate() = 0;  // torque off; safe to call twice
  // The present actuator positions and, if `frame` is given, the latest camera frame.
  virtual Status read(HandReading* reading, CameraFrame* frame) = 0;
  // A hint for the next read's frame only: its consumer needs no more than `region` (px) of the
  // image. A backend that can read out a window (the twin renders one) may return just that
  // window and say so in CameraFrame::region; one that cannot ignores the hint and reads the
  // whole image. Empty: the whole image.
  virtual void request_region(const cv::Rect& region) { (void)region; }
  // Actuator goals (servo rad), clamped by the backend to its limits; the backend moves toward
  // them for one control period.
  virtual Status write(const Eigen::VectorXd& goals) = 0;
  // What the backend counted and timed so far, for metrics.json (name, value): faults seen on
  // the bus and the camera, the bus cycle, the frame age at use. Empty where there is nothing.
  virtual std::vector<std::pair<std::string, double>> counters() const { return {}; }
};

}  // namespace ijpf::hal
