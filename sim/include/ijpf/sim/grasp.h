// Establishing a fingertip grasp on the twin, the same way for every object: the object is held
// in place (a person handing it over), the fingers close at a steady servo rate until each
// tendon reaches the holding tension, the hand lets the object go, and the grasp settles. The
// object is then held by frictional contact alone.
#pragma once

#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "ijpf/sim/hand_world.h"
#include "ijpf/sim/object_model.h"

namespace ijpf::sim {

struct GraspSettings {
  // N per tendon: a servo load of 0.42 N m on the 10.5 mm spool, a third of the current limit.
  // With 20 N the object moved 4 to 10 mm per actuator rad; 40 N gives 10 to 33 (twin sweep).
  double holding_tension = 40.0;
  double close_rate = 0.5;        // rad/s of servo goal while closing
  double hold_s = 0.3;            // settling while the object is still held in place
  double settle_s = 1.0;          // settling after release
  double max_close_s = 5.0;       // a finger that has not reached the tension by then found nothing
};

// Where the object is put before closing: its local height that the fingertip pads close on,
// and its position and yaw in the palm plane.
struct Placement {
  double contact_height = 0.0;  // m, object frame z at the pads
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();  // m, palm frame
  double yaw = 0.0;             // rad about the palm normal
};
// The object's own <ijpf:grasp> placement; by default the pads a quarter of the object's height
// below its top, centred over the palm.
Placement default_placement(const ObjectModel& object);

struct GraspResult {
  bool ok = false;
  std::string failure;              // why not, when not ok
  std::vector<double> servo_goals;  // rad, per tendon: the grasp's actuator positions
  Eigen::Isometry3d X_PO = Eigen::Isometry3d::Identity();  // the object after settling
  double release_shift = 0.0;       // m, how far the POM moved when the hand let go
};

// Adds the object to the world (which must hold none) and grasps it. ok means: every tendon
// reached the holding tension, all fingertips touch the object after release, and no finger
// joint rests on a limit (a fingertip grasp, not a clamp).
GraspResult establish_grasp(HandWorld& world, const ObjectModel& object, const Placement& placement,
                            const GraspSettings& settings = {});

// Height of the fingertip pads' centres above the palm with straight fingers (m).
double straight_pad_height(const HandModel& model);

}  // namespace ijpf::sim
