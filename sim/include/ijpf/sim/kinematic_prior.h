// The prior distribution of inverse Jacobians made offline from a kinematic model of the hand
// (paper, section III-C), built from the same URDF and tendon data as the twin but without its
// dynamics, so that 500,000 samples take seconds.
//
// One sample is a hand-object system: every finger joint uniform within its limits, a POM
// uniform in the camera's view (uniform over the image, depth uniform in a range), the
// fingertips (pad centres) holding the object as a rigid body (their distances constant). A move
// of one finger actuator shortens that finger's tendon by r_spool * du and leaves the others'
// lengths (r_p dq_p + r_d dq_d) unchanged; with the three fingertip distances that fixes the six
// joint rates (one 6 x 6 solve), the fingertip motions fix the object's twist (least squares on
// three points), and the twist moves the POM. That is the limit of the paper's +-0.00025 rad
// finite differences as the move goes to zero, without their rounding. The Jacobian's
// pseudoinverse goes into the distribution.
//
// Samples that are no hand-object system are drawn again: fingertips that could not hold one
// object (closer than `min_grip` or farther apart than `max_grip`, or below the palm), a
// singular constraint system, or a position Jacobian with condition number above
// `max_condition` (the twin's grasps are at 2 to 7).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <string>

#include "ijpf/filter/prior.h"
#include "ijpf/hal/camera.h"
#include "ijpf/sim/hand_model.h"

namespace ijpf::sim {

struct PriorSettings {
  std::int64_t samples = 500000;
  int pose_dims = 3;          // 3: position; 6: position and rotation
  std::uint64_t seed = 1;
  int threads = 0;            // 0: OpenMP's default
  double min_depth = 0.06;    // m, POM depth range in front of the camera
  double max_depth = 0.15;
  double min_grip = 0.02;     // m, fingertip (pad centre) distances of a held object
  double max_grip = 0.09;
  double max_condition = 50;  // of the 3 x 3 position Jacobian
  hal::CameraIntrinsics camera;
};

struct PriorReport {
  std::int64_t accepted = 0, rejected = 0;
  double seconds = 0;
};

// Throws std::invalid_argument on bad settings or a hand without three tendon fingers with a
// sphere pad each. `progress(done, total)` is called now and then from one thread.
filter::Prior make_kinematic_prior(const HandModel& hand, const PriorSettings& settings,
                                   PriorReport* report = nullptr,
                                   const std::function<void(std::int64_t, std::int64_t)>& progress = {});

// One sample's Jacobian (6 x actuators: POM velocity in the camera frame, then its angular
// velocity, per actuator rad) at given joint angles (indexed like hand.joints) and POM (camera
// frame); false if the constraint system is singular. For tests and tools.
bool kinematic_jacobian(const HandModel& hand, const std::vector<double>& q,
                        const Eigen::Vector3d& pom_C, Eigen::MatrixXd* J);

}  // namespace ijpf::sim
