// The paper's error figures for a followed path: the stepwise error (Table II: the absolute
// goal-minus-POM difference per axis at every control step), the waypoint error (section IV-D:
// the L2 norm at the end of each segment) and the path error (distance from the POM to the goal
// polyline at every step; unlike the stepwise error it does not shrink when waypoints are packed
// closer).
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
  // One control step: the waypoint aimed at and the POM measured then.
  void add_step(const Eigen::Vector3d& goal, const Eigen::Vector3d& pom);
  Summary stepwise(int axis) const;  // m
  Summary path_error() const;        // m
  static Summary waypoint_error(const std::vector<WaypointResult>& results);  // m
  int steps() const { return static_cast<int>(path_.size()); }

 private:
  Path goal_;
  std::vector<double> abs_[3], path_;
};

}  // namespace ijpf::control
