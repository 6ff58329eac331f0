// Algorithm 2 of the paper: move the POM through a list of waypoints with the estimated inverse
// Jacobian, u_t = J^+ chi_delta (equation 10), until it is within a tolerance of each waypoint.
// No Bullet, OpenCV or serial code: the same follower runs on the twin and on the real hand.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "ijpf/control/path.h"

namespace ijpf::control {

struct FollowerSettings {
  double tolerance = 1e-3;          // m; the paper's 1 mm waypoint tolerance
  int max_steps_per_waypoint = 50;  // then the waypoint is given up (counted, not reached)
  // Largest actuator change in one step (rad): a larger u is scaled down as a whole, so its
  // direction (what J^+ asked for) is kept.
  double max_actuator_step = 0.02;
  // With the tag lost, hold still for up to this many steps (waiting for it to come back),
  // then stop with kTagLost.
  int max_lost_steps = 25;
  // Grip guard, an addition to Algorithm 2 (off at 0): with three actuators, equation 10 fixes
  // the POM's depth along with x and y, and where a path needs it, it lets a finger go slack
  // until the object drops. When the smallest actuator load falls below grip_floor (N m, as the
  // servos report it), the step steers x and y only, and the actuator direction that J^+ says
  // moves the POM along z alone (its third column) is added, signed to wind the slackest
  // tendon: enough that no actuator under the floor that this direction winds lets out, plus
  // grip_gain rad per N m of the slackest's shortfall. The POM's depth gives way instead of the
  // grip. One direction cannot hold every tendon: where it lets out another actuator under the
  // floor, the slackest is the one held.
  double grip_floor = 0.0;
  double grip_gain = 0.05;
  // The guard's other side (off at 0): when the largest actuator load rises above grip_ceiling
  // (N m), the step steers x and y only and adds J^+'s z column signed to let the tightest
  // tendon out: enough that no actuator over the ceiling winds further, plus grip_gain rad per
  // N m over. Where the object jams short of a goal, equation 10 winds one tendon on while the
  // POM stands still, until the object slips out (the twin's star: 88 to 100 N, where half the
  // runs that went well stayed under 73 N; BENCHMARKS.md). The floor comes first when both apply.
  double grip_ceiling = 0.0;
  // An addition to Algorithm 2 (off at 0): at the waypoints given to settle_at() (a shape's
  // defining points, its segment ends) the tolerance is this instead, so corners are drawn to it
  // rather than cut by up to `tolerance` (m; at most `tolerance`). While the grip guard holds
  // (an actuator load under grip_floor or over grip_ceiling), a settle point is reached at `tolerance` in x and y, as
  // any other waypoint: the grip comes before the corner (on the twin's star, settling with a
  // tendon under the floor let the depth run 2 to 3 mm and dropped the pear; BENCHMARKS.md).
  double settle_tolerance = 0.0;
  // Steps a settle point is held to settle_tolerance; from then on it is reached at `tolerance`.
  // A corner the POM cannot be drawn into (the object jammed, a tendon winding on against it)
  // is left rather than pressed until the object slips out.
  int settle_max_steps = 12;
};

enum class FollowStatus {
  kMoving,     // an actuator change to apply
  kReached,    // the current waypoint was reached this step (the change moves to the next)
  kWaiting,    // the tag is lost: hold still
  kDone,       // every waypoint handled
  kTagLost,    // lost for longer than max_lost_steps: stopped
};
const char* to_string(FollowStatus s);

struct FollowStep {
  FollowStatus status = FollowStatus::kMoving;
  Eigen::VectorXd du;         // actuator change to apply now (zero when holding or done)
  int waypoint = 0;           // index of the waypoint aimed at
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();  // that waypoint (m, camera frame)
  bool grip = false;          // the grip guard (its floor or its ceiling) shaped this step
};

// The outcome of one waypoint, for the metrics.
struct WaypointResult {
  int index = 0;
  bool reached = false;
  // Reached with the grip guard (floor or ceiling) holding the depth free: within the tolerance
  // in x and y, not in 3-D (counted apart from waypoints reached in 3-D).
  bool xy_only = false;
  int steps = 0;
  Eigen::Vector3d goal = Eigen::Vector3d::Zero();
  Eigen::Vector3d pom = Eigen::Vector3d::Zero();  // where the POM was when it ended
};

class PathFollower {
 public:
  // jinv: actuators x pose dims (3: position; 6: position then rotation, whose rotation columns
  // are given a zero rotation change: the orientation is not steered). `waypoints` are absolute
  // (camera frame), the first the first goal. Throws std::invalid_argument on bad shapes or NaN.
  PathFollower(const Eigen::MatrixXd& jinv, Path waypoints, const FollowerSettings& settings);

  // One control step from the POM position measured now (nullopt: the tag is lost) and the
  // actuator loads (N m; needed, one per actuator, when the grip guard is on).
  FollowStep step(const std::optional<Eigen::Vector3d>& pom, const Eigen::VectorXd& efforts = {});

  bool done() const { return index_ >= static_cast<int>(waypoints_.size()) || stopped_; }
  int waypoints_reached() const;
  const std::vector<WaypointResult>& results() const { return results_; }
  const Path& waypoints() const { return waypoints_; }
  // The actuator change J^+ asks for to move the POM by `delta` (m), before the step limit.
  Eigen::VectorXd command(const Eigen::Vector3d& delta) const;
  // A new J^+ from here on (an estimator that goes on learning, issue 19): same rows, 3 or 6
  // columns, finite; false (and the old one kept) otherwise.
  bool set_jinv(const Eigen::MatrixXd& jinv);
  // The waypoints (indices) held to settle_tolerance; throws std::invalid_argument for an index
  // out of range, or when settle_tolerance is 0.
  void settle_at(const std::vector<int>& indices);
  double tolerance_at(int index) const {
    return settle_[static_cast<std::size_t>(index)] ? s_.settle_tolerance : s_.tolerance;
  }

 private:
  // A guarded step toward `delta`: its x-y by equation 10, plus J^+'s z column signed to wind
  // actuator k in (floor) or to let it out (ceiling); FollowerSettings::grip_floor and grip_ceiling.
  Eigen::VectorXd guarded_command(const Eigen::Vector3d& delta, const Eigen::VectorXd& efforts, Eigen::Index k,
                                  bool floor) const;

  Eigen::MatrixXd jinv_position_;
  Path waypoints_;
  FollowerSettings s_;
  int index_ = 0, steps_ = 0, lost_ = 0;
  bool stopped_ = false;
  std::vector<WaypointResult> results_;
  std::vector<char> settle_;  // per waypoint
};

}  // namespace ijpf::control
