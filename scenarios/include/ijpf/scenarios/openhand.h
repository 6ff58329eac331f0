// The Yale OpenHand lab's interface (grablab/openhand_node, ROS 1) over hal::Hand, with no ROS in
// it: ros/ wraps this in roscpp services and topics, and a ROS 2 port would wrap the same class.
//
// openhand_node's servo positions are normalised per servo, in its order (abduction, right
// finger, left finger, thumb for the Model O): 0 open, 1 closed. For servo i with minimum m_i
// (its `motor_offset`) and travel t_i (Model O: 0.37 for the abduction, max_close 0.7 for a
// finger), M_i = m_i + t_i, max_enc 4095 (XM, MX) or 1023 (RX):
//   encoder = int(max_enc * (m_i + a * t_i))   direction +1
//   encoder = int(max_enc * (M_i - a * t_i))   direction -1 (the left finger)
// and back, unclamped: a = (enc / max_enc - m_i) / t_i (or (M_i - enc / max_enc) / t_i).
// The encoder counts then become the HAL's actuator angles through the hardware file (its IDs,
// directions and open counts: u = direction * (count - open_count) * 2 pi / counts per turn), on
// the twin as on the hand, so a `pos` means the same servo position on both and on openhand_node.
//
// What differs from openhand_node (docs/ros.md): a request with the wrong number of values, a NaN
// or a value outside [0, 1] gets err = 1 and moves nothing (openhand_node clamps with a warning
// and moves); the abduction is held where the hardware file says (the paper's 45 degrees), so its
// value is kept as `ref` and not moved to; torque control is not offered (err = 1, no motion);
// the backend clamps each finger to its range (the twin: the grasp's goals +- the scenario's
// range; the hand: [0, max_rad]).
#pragma once

#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "ijpf/dynamixel/dynamixel_hand.h"
#include "ijpf/hal/camera.h"
#include "ijpf/scenarios/backend.h"
#include "ijpf/scenarios/experiment.h"

namespace ijpf::scenarios {

// openhand_node's private parameters (its names), as its launch file loads them from YAML.
struct OpenHandParams {
  std::string openhand_type = "Model_O";
  std::vector<int> servo_ids;          // abduction, right, left, thumb
  std::string servo_type;              // RX, MX or XM
  std::vector<double> motor_offset;    // each servo's minimum m_i, as a fraction of max_enc
  double abduction_limit = 1;          // accepted; the abduction is held (see above)
};

// The normalised positions <-> encoder counts <-> the HAL's actuator angles, for one hand.
class OpenHandMap {
 public:
  static constexpr int kServos = 4;
  static constexpr double kMaxClose = 0.7;     // openhand_node's Model_O.max_close
  static constexpr double kAdductAmount = 0.37;  // Model_O.adduct_amount
  // Checks the parameters against the hardware file: the type is Model_O, four IDs that are the
  // file's abduction, right, left and thumb IDs in that order, a servo_type of the file's servo
  // model, four minimums in [0, 1). Throws std::invalid_argument naming the parameter.
  OpenHandMap(const OpenHandParams& params, const dynamixel::HandConfig& hardware);

  int max_enc() const { return max_enc_; }
  int direction(int servo) const { return dir_[servo]; }
  // The HAL actuator index of an openhand servo (-1 for the abduction).
  int actuator(int servo) const { return actuator_[servo]; }
  std::int64_t count_of(int servo, double a) const;      // a in [0, 1], unchecked
  double normalised(int servo, std::int64_t count) const;
  double rad_of_count(int servo, std::int64_t count) const;   // a finger's u
  std::int64_t count_of_rad(int servo, double u) const;
  std::int64_t abduction_count() const { return abduction_count_; }  // where it is held
  double abduction_rad() const;  // its angle from the zero count (rad)
  const std::string& name(int servo) const { return names_[servo]; }  // abduction, right, left, thumb
  double stall_torque_nm() const { return stall_torque_nm_; }
  double torque_per_amp() const { return torque_per_amp_; }

 private:
  int max_enc_ = 4095;
  double counts_per_rev_ = 4096;
  std::int64_t abduction_count_ = 0;
  int abduction_direction_ = 1;
  std::int64_t abduction_zero_ = 0;
  double stall_torque_nm_ = 0, torque_per_amp_ = 0;
  int dir_[kServos] = {1, 1, -1, 1};
  double min_[kServos] = {0, 0, 0, 0};
  double travel_[kServos] = {kAdductAmount, kMaxClose, kMaxClose, kMaxClose};
  int actuator_[kServos] = {-1, -1, -1, -1};
  std::vector<dynamixel::FingerServo> fingers_;  // by openhand servo (index 0 unused)
  std::string names_[kServos] = {"abduction", "right", "left", "thumb"};
};

// Where the node's topics go: ros/ publishes them; tests collect them. Called on the node's
// control thread (and the experiment's), never two at once.
class OpenHandOutputs {
 public:
  virtual ~OpenHandOutputs() = default;
  // The actuators (and, on the twin, its revolute joints): rad, N m (NaN where not measured).
  virtual void joints(const std::vector<std::string>& names, const std::vector<double>& positions,
                      const std::vector<double>& efforts) = 0;
  virtual void pom(const Eigen::Vector3d& pom_m) = 0;  // the tracked POM, camera frame, m
  virtual void image(const cv::Mat& bgr, const hal::CameraIntrinsics& camera) = 0;
};

struct OpenHandNodeOptions {
  std::string backend = "sim";   // sim or dynamixel
  std::string scenario;          // the object (its tag) and, on the twin, the grasp and its seed
  std::optional<std::uint64_t> seed;  // overrides the scenario's
  std::string hardware = "hal/config/model_o_xm430.yaml";  // counts <-> rad on both; the hand on dynamixel
  HardwareOverrides overrides;   // servo_port -> port
  double period_s = 0.02;        // the control cycle (the twin: simulated and, paced, wall seconds)
  double camera_hz = 10;         // palm camera images and the tracked POM, per wall second (0: none)
  double experiment_speed = 1;   // the twin's experiment: simulated s per wall s (0: as fast as it runs)
  std::FILE* log = stderr;       // one line per event
};

struct ServoReadings {
  std::vector<float> pos;        // normalised, unclamped
  std::vector<std::int32_t> enc; // encoder counts
  std::vector<float> ref;        // the last accepted command (at start: the positions)
};

struct ExperimentRequest {
  std::string scenario;          // a file, or the name of a shipped one (heart_small)
  std::uint64_t seed = 0;        // 0: the scenario's
  std::vector<std::string> sets; // key=value, as `ijpf run --set`
  std::vector<Eigen::Vector3d> path_mm;  // given: the path to follow instead (mm, from the start)
  bool identify_only = false;
  bool video = false;
  std::string out;               // empty: runs/<name>-<seed>/
};

struct ExperimentReply {
  int err = 0;                   // 0: ran to its end (see exit_code), 1: could not run
  std::string message;
  int exit_code = 0;             // as `ijpf run` exits
  std::string out;
  Eigen::MatrixXd jinv;          // the estimate (rad per m), empty when identification failed
  nlohmann::json metrics;        // metrics.json (identify_only: the summary)
};

// openhand_node's services over one backend, with a control thread that writes the goals and
// reads the hand every period, paced to the wall clock, and ijpf's experiment run on demand.
class OpenHandNode {
 public:
  // Loads the scenario and the hardware file and checks the parameters (std::invalid_argument or
  // ScenarioError naming what was wrong); start() then configures and activates the hand.
  OpenHandNode(OpenHandNodeOptions options, OpenHandParams params, OpenHandOutputs* outputs);
  ~OpenHandNode();
  OpenHandNode(const OpenHandNode&) = delete;
  OpenHandNode& operator=(const OpenHandNode&) = delete;

  void start();   // throws std::runtime_error when the hand cannot start (no grasp, no servo)
  void stop();    // torque off; safe twice
  const OpenHandMap& map() const { return map_; }

  struct Reply {
    int err = 0;
    std::string message;  // why, when err is set
  };
  Reply move_servos(const std::vector<float>& pos);
  ServoReadings read_servos();
  Reply torque_servos(const std::vector<std::int32_t>& indices, const std::vector<float>& torques);
  Reply set_operating_mode(const std::vector<bool>& pos_control, const std::vector<std::int32_t>& indices);
  Reply hold_servos(std::int32_t offset_scale);
  // openhand_node's units: load in 0.1 % of the servo's stall torque (its Present Load register),
  // current in mA (0 where the servo model reports none, as openhand_node does for the RX),
  // temperature NaN (no backend here measures it). The abduction's load and current: NaN.
  std::vector<float> read_load();
  std::vector<float> read_current();
  std::vector<float> read_temperature();
  // Runs the experiment (the control thread paused, the services answering err = 1 meanwhile):
  // on the twin a fresh twin of the request's scenario, as `ijpf run` makes it, paced by
  // experiment_speed; on the hand, the hand itself (released by the node and taken again after).
  ExperimentReply run_experiment(const ExperimentRequest& request);
  bool busy() const { return busy_; }

 private:
  void control_loop();
  void stop_thread();
  hal::Status start_hand();
  void publish(const hal::HandReading& r, const hal::CameraFrame* frame);
  Reply refuse_if_busy() const;
  void say(const std::string& m) const;

  OpenHandNodeOptions options_;
  Scenario scenario_;
  dynamixel::HandConfig hardware_;
  OpenHandMap map_;
  OpenHandOutputs* outputs_;
  Backend backend_;
  std::unique_ptr<hal::TagTracker> tracker_;

  mutable std::mutex mutex_;     // the goals, the last reading, ref
  Eigen::VectorXd goals_;        // HAL actuators, rad
  hal::HandReading last_;
  bool have_reading_ = false;
  std::vector<float> ref_;
  std::string hand_error_;       // the backend's last failure, for every reply after it
  bool abduction_warned_ = false;
  std::atomic<bool> busy_{false}, running_{false};
  std::thread thread_;
  std::mutex experiment_mutex_;
};

}  // namespace ijpf::scenarios
