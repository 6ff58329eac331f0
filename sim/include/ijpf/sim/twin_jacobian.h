// The twin's own Jacobian at a grasp, by central differences of servo moves: the reference the
// prior (section III-C) and the particle filter are checked against.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "ijpf/sim/hand_world.h"

namespace ijpf::sim {

struct TwinJacobian {
  double step = 0.0;      // rad, each actuator moved by +-step about the grasp
  Eigen::MatrixXd J;      // 6 x actuators: POM position (m) then rotation vector (rad) per rad
  Eigen::MatrixXd jinv;   // actuators x 6: pseudoinverse of J
  Eigen::MatrixXd jinv_position;  // actuators x 3: pseudoinverse of J's position rows
  double condition_position = 0.0;  // of J's position rows
};

// Moves each actuator to goals + step, then goals - step (settle_s after each, back to the goals
// in between), and differences the POM poses: rotation change as the rotation vector of
// R(-) R(+)^T, the paper's q_{t-1} * conj(q_t).
TwinJacobian measure_twin_jacobian(HandWorld& world, const std::vector<double>& goals, double step,
                                   double settle_s = 0.12);

}  // namespace ijpf::sim
