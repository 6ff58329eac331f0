#include "ijpf/sim/palm_path.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "ijpf/sim/twin_jacobian.h"

namespace ijpf::sim {

PalmPathResult follow_palm_path(HandWorld& world, std::vector<double>* goals, const std::vector<Eigen::Vector2d>& waypoints,
                                const PalmPathSettings& s) {
  const int n = static_cast<int>(goals->size());
  const int settle = std::max(1, static_cast<int>(std::lround(s.settle_s / world.time_step())));
  auto apply = [&] {
    for (int t = 0; t < n; ++t) world.set_servo_goal(t, (*goals)[t]);
    world.step(settle);
  };
  auto slackest = [&] {
    double m = INFINITY;
    for (int t = 0; t < n; ++t) m = std::min(m, world.tendon_tension(t));
    return m;
  };
  PalmPathResult r;
  apply();
  const Eigen::Vector3d p0 = world.pom_pose().translation();
  const Eigen::Matrix3d R0 = world.object_pose().linear();
  r.min_tension = slackest();
  Eigen::MatrixXd jxy;
  for (std::size_t k = 0; k < waypoints.size(); ++k) {
    if (k % static_cast<std::size_t>(std::max(1, s.jacobian_every)) == 0) {
      jxy = measure_twin_jacobian(world, *goals, s.jacobian_step).J.topRows(2);
      apply();
    }
    // The pseudoinverse of the x-y rows and the direction they leave free.
    const Eigen::MatrixXd jp = jxy.completeOrthogonalDecomposition().pseudoInverse();
    const Eigen::MatrixXd null = Eigen::MatrixXd::Identity(n, n) - jp * jxy;
    Eigen::VectorXd free_dir = null * Eigen::VectorXd::Ones(n);
    if (free_dir.norm() > 1e-9) free_dir.normalize();
    Eigen::Vector2d err = Eigen::Vector2d::Zero();
    for (int c = 0; c < s.corrections; ++c) {
      err = waypoints[k] - (world.pom_pose().translation() - p0).head<2>();
      if (err.norm() < s.tolerance) break;
      Eigen::VectorXd du = jp * err;
      du += s.squeeze_gain * (s.squeeze_tension - slackest()) * free_dir;
      const double big = du.cwiseAbs().maxCoeff();
      if (big > s.max_step) du *= s.max_step / big;
      for (int t = 0; t < n; ++t) (*goals)[t] += du[t];
      apply();
      r.min_tension = std::min(r.min_tension, slackest());
    }
    const Eigen::Vector3d p = world.pom_pose().translation() - p0;
    err = waypoints[k] - p.head<2>();
    if (err.norm() > s.lost_error || world.object_contacts().size() < 2) {
      const double turned = Eigen::AngleAxisd(R0.transpose() * world.object_pose().linear()).angle();
      char b[160];
      std::snprintf(b, sizeof b, "waypoint %zu: the POM is %.1f mm from it, the object has turned %.0f deg, %zu links touch it", k,
                    1e3 * err.norm(), turned * 180 / M_PI, world.object_contacts().size());
      r.stopped = b;
      return r;
    }
    r.worst_error = std::max(r.worst_error, err.norm());
    r.pom.push_back(p);
    r.waypoints_reached = static_cast<int>(k) + 1;
  }
  r.completed = true;
  return r;
}

std::vector<Eigen::Vector2d> palm_line(double angle, double length, double spacing) {
  std::vector<Eigen::Vector2d> w;
  const int m = std::max(1, static_cast<int>(std::ceil(length / spacing - 1e-9)));
  for (int i = 1; i <= m; ++i) w.push_back(length * i / m * Eigen::Vector2d(std::cos(angle), std::sin(angle)));
  return w;
}

std::vector<Eigen::Vector2d> palm_square(const Eigen::Vector2d& centre, double side, double spacing,
                                         int first_corner, bool clockwise) {
  const double h = side / 2;
  const Eigen::Vector2d corner[4] = {{-h, -h}, {h, -h}, {h, h}, {-h, h}};
  std::vector<Eigen::Vector2d> corners = {centre};
  for (int i = 0; i <= 4; ++i) {
    const int c = ((first_corner + (clockwise ? -i : i)) % 4 + 4) % 4;
    corners.push_back(centre + corner[c]);
  }
  corners.push_back(centre);
  std::vector<Eigen::Vector2d> w;
  Eigen::Vector2d from = Eigen::Vector2d::Zero();
  for (const Eigen::Vector2d& to : corners) {
    const int m = std::max(1, static_cast<int>(std::ceil((to - from).norm() / spacing - 1e-9)));
    for (int i = 1; i <= m; ++i) w.push_back(from + (to - from) * (static_cast<double>(i) / m));
    from = to;
  }
  return w;
}

SquareCrossing search_square(const HandModel& model, const ObjectModel& object, const WorldSettings& ws,
                             const GraspSettings& grasp, const PalmPathSettings& path, const SquareSearch& search,
                             const std::function<void(const SquareTry&)>& progress) {
  if (search.centres.empty()) throw std::invalid_argument("search_square: no square centre to try");
  SquareCrossing out;
  out.best.result.waypoints_reached = -1;
  for (const Eigen::Vector2d& centre : search.centres)
    for (double squeeze : search.squeeze_tensions)
      for (int corner : search.first_corners)
        for (int way = 0; way < (search.both_ways ? 2 : 1); ++way) {
          SquareTry t;
          t.centre = centre;
          t.squeeze_tension = squeeze;
          t.first_corner = corner;
          t.clockwise = way == 1;
          const auto waypoints = palm_square(centre, search.side, search.spacing, corner, t.clockwise);
          t.waypoints = static_cast<int>(waypoints.size());
          HandWorld world(model, ws);
          const GraspResult g = establish_grasp(world, object, default_placement(object), grasp);
          if (!g.ok) throw std::runtime_error(object.name + ": no grasp: " + g.failure);
          std::vector<double> goals = g.servo_goals;
          PalmPathSettings settings = path;
          settings.squeeze_tension = squeeze;
          t.result = follow_palm_path(world, &goals, waypoints, settings);
          ++out.tries;
          if (progress) progress(t);
          if (t.result.waypoints_reached > out.best.result.waypoints_reached) out.best = t;
          if (t.result.completed) return out;
        }
  return out;
}

}  // namespace ijpf::sim
