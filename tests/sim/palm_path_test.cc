// Carrying the POM parallel to the palm with the twin's own Jacobian (sim/palm_path.h).
#include <gtest/gtest.h>

#include <cmath>

#include "ijpf/sim/grasp.h"
#include "ijpf/sim/palm_path.h"

namespace ijpf::sim {
namespace {

TEST(PalmPath, LinesAndSquaresHaveTheirGeometry) {
  const auto line = palm_line(M_PI / 2, 0.003, 0.0005);
  ASSERT_EQ(line.size(), 6u);
  EXPECT_NEAR(line.back().x(), 0.0, 1e-15);
  EXPECT_NEAR(line.back().y(), 0.003, 1e-15);
  for (std::size_t i = 1; i < line.size(); ++i) EXPECT_NEAR((line[i] - line[i - 1]).norm(), 0.0005, 1e-15);
  // Out to the centre, half a diagonal out to a corner, 4 sides of 15 mm, half a diagonal back
  // to the centre: every step at most 0.5 mm.
  const Eigen::Vector2d c(0.001, -0.002);
  const auto sq = palm_square(c, 0.015, 0.0005);
  double length = 0, longest = 0;
  Eigen::Vector2d prev = Eigen::Vector2d::Zero();
  Eigen::Vector2d lo = sq.front(), hi = sq.front();
  for (const auto& p : sq) {
    length += (p - prev).norm();
    longest = std::max(longest, (p - prev).norm());
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    prev = p;
  }
  EXPECT_LE(longest, 0.0005 + 1e-12);
  EXPECT_NEAR(length, c.norm() + 2 * 0.0075 * std::sqrt(2.0) + 4 * 0.015, 1e-9);
  EXPECT_NEAR(lo.x(), c.x() - 0.0075, 1e-12);
  EXPECT_NEAR(hi.y(), c.y() + 0.0075, 1e-12);
  EXPECT_NEAR((sq.back() - c).norm(), 0.0, 1e-15);
}

TEST(PalmPath, CarriesTheCylinderThreeMillimetresAndBack) {
  // Along the palm's x axis and back, with gravity toward the palm: the ground truth says where
  // the POM went, not the follower's own bookkeeping.
  const HandModel model = load_hand_model(IJPF_SOURCE_DIR "/urdf/model_o.urdf");
  const ObjectModel object = load_object_model(IJPF_SOURCE_DIR "/urdf/objects/yellow_cylinder.urdf");
  WorldSettings ws;
  ws.gravity_P = Eigen::Vector3d(0, 0, -9.81);
  HandWorld world(model, ws);
  const GraspResult g = establish_grasp(world, object, default_placement(object));
  ASSERT_TRUE(g.ok) << g.failure;
  std::vector<double> goals = g.servo_goals;
  for (int t = 0; t < 3; ++t) world.set_servo_goal(t, goals[t]);
  world.step(60);
  const Eigen::Vector3d start = world.pom_pose().translation();
  std::vector<Eigen::Vector2d> path = palm_line(0, 0.003, 0.0005);
  const std::vector<Eigen::Vector2d> back = palm_line(M_PI, 0.003, 0.0005);
  for (const auto& b : back) path.push_back(path[5] + b);
  PalmPathSettings s;
  const PalmPathResult r = follow_palm_path(world, &goals, path, s);
  ASSERT_TRUE(r.completed) << r.stopped;
  EXPECT_EQ(r.waypoints_reached, 12);
  EXPECT_LT(r.worst_error, 0.0005);
  EXPECT_GT(r.min_tension, 5.0);  // no finger let go
  // At the far end the POM was 3 mm along x, and it came back.
  EXPECT_NEAR(r.pom[5].x(), 0.003, 0.0005);
  EXPECT_NEAR(r.pom[5].y(), 0.0, 0.0005);
  const Eigen::Vector3d end = world.pom_pose().translation() - start;
  EXPECT_LT(end.head<2>().norm(), 0.0005);
  EXPECT_EQ(world.object_contacts().size() >= 3, true);
}

}  // namespace
}  // namespace ijpf::sim
