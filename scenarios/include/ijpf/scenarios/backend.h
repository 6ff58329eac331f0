// The backend a scenario runs on, made from the scenario and the backend options: the twin
// (`--hal sim`) or a physical Model O over Dynamixel servos (`--hal dynamixel`), with the
// object's description (its tag and POM) and, on the twin only, the ground truth that recorders
// compare against. The stages never see the ground truth.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "ijpf/hal/hand.h"
#include "ijpf/scenarios/hardware.h"
#include "ijpf/scenarios/scenario.h"
#include "ijpf/sim/object_model.h"

namespace ijpf::scenarios {

struct BackendOptions {
  std::string hal = "sim";                                 // sim or dynamixel
  std::string hardware = "hal/config/model_o_xm430.yaml";  // dynamixel: the hand's hardware file
  HardwareOverrides overrides;                             // dynamixel: --port, --baud, ...
};

// What only a simulator knows, for recorders and metrics (a real hand has no such sensor).
class GroundTruth {
 public:
  virtual ~GroundTruth() = default;
  virtual Eigen::Vector3d pom_in_camera() const = 0;   // m, the POM's true position
  virtual Eigen::VectorXd tendon_tensions() const = 0; // N, per finger actuator
  virtual cv::Mat outside_view() = 0;                  // BGR, the camera's size
};

// What the seed drew for one trial's grasp on the twin, within the scenario's realism.* ranges
// (all zero, scales 1, where switched off): eight uniform draws from the seed's "grasp" stream,
// always all eight in the same order, so switching one range off leaves the others' draws alone.
struct GraspDraw {
  bool varied = false;
  Eigen::Vector2d placement = Eigen::Vector2d::Zero();  // m, palm plane
  double yaw = 0.0;                                     // rad
  double friction_scale = 1.0, mass_scale = 1.0;
  std::vector<double> servo_offset_counts = std::vector<double>(3, 0.0);  // thumb, right, left
};
GraspDraw draw_grasp(const Scenario& scenario);
nlohmann::json to_json(const GraspDraw& draw);  // mm and degrees, as metrics.json records it

struct Backend {
  std::unique_ptr<hal::Hand> hand;      // made, not configured
  sim::ObjectModel object;              // the scenario's object: its tag and POM offset
  std::unique_ptr<GroundTruth> truth;   // the twin's; null on hardware
  std::string description;              // for progress: what it is and where
  std::optional<GraspDraw> grasp;       // the twin's trial; empty on hardware
};

// Throws ScenarioError (or std::invalid_argument for a bad hardware file) naming the file.
Backend make_backend(const Scenario& scenario, const BackendOptions& options);

}  // namespace ijpf::scenarios
