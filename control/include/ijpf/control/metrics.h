// The paper's error figures for a followed path, as docs/scenarios.md defines them:
// - the stepwise error (section IV-C, Table II: "the absolute difference between the goal
//   position and the position of the POM ... at every control step", per axis) in two readings:
//   `lag`, the goal chosen for a step against the POM measured before it (what the follower saw
//   when it chose the goal: while the follower moves, never below the waypoint tolerance in
//   norm, since the goal chosen is the first waypoint farther than that), and `step_result`, the goal a step aimed at against the
//   POM measured after that step (how close the step got to where it was sent);
// - the waypoint error (section IV-D: the L2 norm "at the end of a path segment"), at the
//   waypoints given (a shape's defining points) or at every waypoint;
// - the path error: the distance from the POM to the goal polyline at every control step, which,
//   unlike both stepwise readings, does not depend on the tolerance or the waypoint spacing.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "ijpf/control/follower.h"
#include "ijpf/control/path.h"

namespace ijpf::control {

struct Summary {
  double mean = 0, std = 0, max = 0;
  int count = 0;
};
Summary summarize(const std::vector<double>& values);  // std: population (divides by n)

class PathMetrics {
 public:
  explicit PathMetrics(Path goal_path) : goal_(std::move(goal_path)) {}
  // A control step's goal and the POM measured before the step: the lag reading and the path
  // error.
  void add_step(const Eigen::Vector3d& goal, const Eigen::Vector3d& pom_before);
  // The goal a step aimed at and the POM measured after the step: the step-result reading.
  void add_step_result(const Eigen::Vector3d& goal, const Eigen::Vector3d& pom_after);
  Summary lag(int axis) const;          // m, |goal - POM| along axis 0, 1, 2
  Summary step_result(int axis) const;  // m
  Summary path_error() const;           // m
  int steps() const { return static_cast<int>(path_.size()); }

  // The L2 error where the follower left each waypoint: of every result, or of those whose
  // index is in `indices` (the defining points), each counted once.
  static Summary waypoint_error(const std::vector<WaypointResult>& results);  // m
  static Summary waypoint_error(const std::vector<WaypointResult>& results, const std::vector<int>& indices);

 private:
  Path goal_;
  std::vector<double> lag_[3], result_[3], path_;
};

}  // namespace ijpf::control
