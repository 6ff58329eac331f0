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
  for (int a = 0; a < 3; ++a) lag_[a].push_back(std::abs(goal[a] - pom[a]));
  path_.push_back(distance_to_path(goal_, pom));
}

void PathMetrics::add_step_result(const Eigen::Vector3d& goal, const Eigen::Vector3d& pom) {
  for (int a = 0; a < 3; ++a) result_[a].push_back(std::abs(goal[a] - pom[a]));
}

Summary PathMetrics::lag(int axis) const { return summarize(lag_[axis]); }
Summary PathMetrics::step_result(int axis) const { return summarize(result_[axis]); }
Summary PathMetrics::path_error() const { return summarize(path_); }

Summary PathMetrics::waypoint_error(const std::vector<WaypointResult>& results) {
  std::vector<double> e;
  for (const auto& r : results) e.push_back((r.goal - r.pom).norm());
  return summarize(e);
}

Summary PathMetrics::waypoint_error(const std::vector<WaypointResult>& results, const std::vector<int>& indices) {
  std::vector<int> wanted = indices;
  std::sort(wanted.begin(), wanted.end());
  wanted.erase(std::unique(wanted.begin(), wanted.end()), wanted.end());
  std::vector<double> e;
  for (const auto& r : results)
    if (std::binary_search(wanted.begin(), wanted.end(), r.index)) e.push_back((r.goal - r.pom).norm());
  return summarize(e);
}

}  // namespace ijpf::control
