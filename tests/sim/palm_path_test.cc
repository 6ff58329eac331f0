// Carrying the POM parallel to the palm with the twin's own Jacobian (sim/palm_path.h).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>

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

  // Corners in the order visited: from corner 0 (-x -y) counter-clockwise by default; from
  // corner 2 (+x +y) clockwise: 2, 1, 0, 3 and 2 again.
  auto corners_of = [&](const std::vector<Eigen::Vector2d>& path) {
    const Eigen::Vector2d k[4] = {{-0.0075, -0.0075}, {0.0075, -0.0075}, {0.0075, 0.0075}, {-0.0075, 0.0075}};
    std::vector<int> seen;
    for (const auto& p : path)
      for (int i = 0; i < 4; ++i)
        if ((p - c - k[i]).norm() < 1e-12) seen.push_back(i);
    return seen;
  };
  EXPECT_EQ(corners_of(sq), (std::vector<int>{0, 1, 2, 3, 0}));
  EXPECT_EQ(corners_of(palm_square(c, 0.015, 0.0005, 2, true)), (std::vector<int>{2, 1, 0, 3, 2}));
}

TEST(PalmPath, ASquareSearchWithNoCentreIsAnError) {
  const HandModel model = load_hand_model(IJPF_SOURCE_DIR "/urdf/model_o.urdf");
  const ObjectModel object = load_object_model(IJPF_SOURCE_DIR "/urdf/objects/yellow_pear.urdf");
  SquareSearch search;
  search.centres.clear();
  EXPECT_THROW(search_square(model, object, WorldSettings(), GraspSettings(), PalmPathSettings(), search),
               std::invalid_argument);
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

// Issue 3, acceptance 2: for each of the eight objects, some actuator sequence carries the POM
// round a 15 x 15 mm square parallel to the palm without dropping the object, palm up (the
// default mounting; `ijpf bench reach --mounting turned-over` reports the other). The sequence
// is the one sim::search_square finds (its default search, the one `ijpf bench reach` runs: the
// square centred on the grasp, then 2 and 3 mm off it toward -x -y, for the pear's sake);
// what the test checks is the twin's ground truth: every waypoint reached (the POM within 3 mm
// of it after its corrections, the worst of them printed: 0.2 to 2.6 mm, a slip the next
// waypoints take back), the POM's positions spanning the square, and at least two links
// touching the object throughout (follow_palm_path stops otherwise).
class SquareWorkspace : public ::testing::TestWithParam<const char*> {};

TEST_P(SquareWorkspace, SomeSequenceCarriesThePomRoundAFifteenMillimetreSquare) {
  const HandModel model = load_hand_model(IJPF_SOURCE_DIR "/urdf/model_o.urdf");
  const ObjectModel object =
      load_object_model(std::string(IJPF_SOURCE_DIR "/urdf/objects/") + GetParam() + ".urdf");
  WorldSettings ws;
  ws.gravity_P = Eigen::Vector3d(0, 0, -9.81);
  const SquareSearch search;
  const SquareCrossing sc = search_square(model, object, ws, GraspSettings(), PalmPathSettings(), search);
  const SquareTry& t = sc.best;
  std::printf("%s: %d of %d waypoints, %d %s (centre %+.0f, %+.0f mm, squeeze %g N, from corner %d%s), "
              "worst error %.2f mm\n",
              GetParam(), t.result.waypoints_reached, t.waypoints, sc.tries, sc.tries == 1 ? "try" : "tries",
              1e3 * t.centre.x(), 1e3 * t.centre.y(), t.squeeze_tension, t.first_corner,
              t.clockwise ? ", clockwise" : "", 1e3 * t.result.worst_error);
  ASSERT_TRUE(t.result.completed) << t.result.stopped;
  Eigen::Vector3d lo = t.result.pom.front(), hi = t.result.pom.front();
  for (const Eigen::Vector3d& p : t.result.pom) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  EXPECT_GT(hi.x() - lo.x(), search.side - 0.002);
  EXPECT_GT(hi.y() - lo.y(), search.side - 0.002);
}

INSTANTIATE_TEST_SUITE_P(Objects, SquareWorkspace,
                         ::testing::Values("yellow_cylinder", "blue_oval", "red_hexagon", "white_cuboid", "blue_prism",
                                           "yellow_pear", "brush", "green_cube"));

}  // namespace
}  // namespace ijpf::sim
