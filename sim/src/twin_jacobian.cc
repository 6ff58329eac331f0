#include "ijpf/sim/twin_jacobian.h"

#include <Eigen/Dense>
#include <cmath>

namespace ijpf::sim {

TwinJacobian measure_twin_jacobian(HandWorld& world, const std::vector<double>& goals, double step,
                                   double settle_s) {
  const int n = static_cast<int>(goals.size());
  const int steps = static_cast<int>(std::lround(settle_s / world.time_step()));
  auto move_to = [&](const std::vector<double>& g) -> Eigen::Isometry3d {
    for (int t = 0; t < n; ++t) world.set_servo_goal(t, g[t]);
    world.step(steps);
    return world.pom_pose();
  };
  TwinJacobian r;
  r.step = step;
  r.J.resize(6, n);
  move_to(goals);
  for (int a = 0; a < n; ++a) {
    std::vector<double> plus = goals, minus = goals;
    plus[a] += step;
    minus[a] -= step;
    const Eigen::Isometry3d Xp = move_to(plus);
    move_to(goals);
    const Eigen::Isometry3d Xm = move_to(minus);
    move_to(goals);
    r.J.block<3, 1>(0, a) = (Xp.translation() - Xm.translation()) / (2 * step);
    const Eigen::AngleAxisd rot(Xm.linear() * Xp.linear().transpose());
    r.J.block<3, 1>(3, a) = rot.angle() * rot.axis() / (2 * step);
  }
  r.jinv = r.J.completeOrthogonalDecomposition().pseudoInverse();
  const Eigen::MatrixXd Jp = r.J.topRows(3);
  r.jinv_position = Jp.completeOrthogonalDecomposition().pseudoInverse();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(Jp);
  const Eigen::VectorXd sv = svd.singularValues();
  r.condition_position = sv(sv.size() - 1) > 0 ? sv(0) / sv(sv.size() - 1) : INFINITY;
  return r;
}

}  // namespace ijpf::sim
