#include "ijpf/control/metrics.h"

#include <algorithm>
#include <cmath>

namespace ijpf::control {

Summary summarize(const std::vector<double>& v) {
  Summary s;
  s.count = static_cast<int>(v.size());
  if (v.empty()) return s;
  double sum = 0;
  for (double x : v) sum += x, s.max = std::max(s.max, x);
  s.mean = sum / v.size();
  double var = 0;
  for (double x : v) var += (x - s.mean) * (x - s.mean);
  s.std = std::sqrt(var / v.size());
  return s;
}

void PathMetrics::add_step(const Eigen::Vector3d& goal, const Eigen::Vector3d& pom) {
  for (int a = 0; a < 3; ++a) abs_[a].push_back(std::abs(goal[a] - pom[a]));
  path_.push_back(distance_to_path(goal_, pom));
}

Summary PathMetrics::stepwise(int axis) const { return summarize(abs_[axis]); }
Summary PathMetrics::path_error() const { return summarize(path_); }

Summary PathMetrics::waypoint_error(const std::vector<WaypointResult>& results) {
  std::vector<double> e;
  for (const auto& r : results) e.push_back((r.goal - r.pom).norm());
  return summarize(e);
}

}  // namespace ijpf::control
