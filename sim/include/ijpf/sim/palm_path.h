// Carrying the grasped object's POM along a path parallel to the palm with the twin's own
// Jacobian: the "some actuator sequence" of issue 3's workspace check, and the tool that maps
// how far the twin's grasps reach. The twin's ground truth closes the loop (no camera, no
// estimator): this measures the hand, not the method.
//
// Each waypoint is an x-y offset (palm frame) from where the POM started. Corrections use the
// pseudoinverse of the x-y rows of a finite-difference Jacobian (re-measured every few
// waypoints); the remaining actuator direction, which moves the object along the palm normal and
// changes the squeeze, keeps the slackest tendon near a set tension, so no finger lets go.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "ijpf/sim/hand_world.h"

namespace ijpf::sim {

struct PalmPathSettings {
  double max_step = 0.01;        // rad: largest actuator change per correction
  int corrections = 6;           // per waypoint, at most
  double tolerance = 0.0002;     // m: a waypoint is reached this close (x-y)
  double settle_s = 0.06;        // simulated s after each correction
  int jacobian_every = 6;        // waypoints between Jacobian measurements
  double jacobian_step = 0.01;   // rad
  double squeeze_tension = 30;   // N: the slackest tendon is held near this
  double squeeze_gain = 0.0005;  // rad per N of shortfall, along the remaining direction
  double lost_error = 0.003;     // m: the POM this far (x-y) from its waypoint: the grasp failed
};

struct PalmPathResult {
  int waypoints_reached = 0;          // in order, before the grasp failed (all: completed)
  bool completed = false;
  double worst_error = 0;             // m, x-y distance from each waypoint after its corrections
  double min_tension = 0;             // N, the slackest tendon seen
  std::string stopped;                // why it stopped early ("" when completed)
  std::vector<Eigen::Vector3d> pom;   // POM offset (palm frame, m) after each reached waypoint
};

// `goals` are the servo goals at the start (the grasp's) and are updated as the path goes.
PalmPathResult follow_palm_path(HandWorld& world, std::vector<double>* goals, const std::vector<Eigen::Vector2d>& waypoints,
                                const PalmPathSettings& settings = {});

// A straight line from the start in direction `angle` (rad, from the palm's x axis) out to
// `length`, and a square of side `side` centred at `centre` (from the start: to the centre,
// the corner at -x -y, then counter-clockwise round, back to the centre), both at `spacing`.
std::vector<Eigen::Vector2d> palm_line(double angle, double length, double spacing);
std::vector<Eigen::Vector2d> palm_square(const Eigen::Vector2d& centre, double side, double spacing);

}  // namespace ijpf::sim
