// The error figures of docs/scenarios.md on paths where the answer is worked out by hand: the two
// stepwise readings (lag, step_result), the waypoint error at the defining points and at every
// waypoint, and the path error.
#include <gtest/gtest.h>

#include <cmath>

#include "ijpf/control/follower.h"
#include "ijpf/control/metrics.h"

namespace ijpf::control {
namespace {

TEST(Metrics, SummariesAndPathErrorFromGeometry) {
  const Summary s = summarize({1, 2, 3, 4});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(1.25));
  EXPECT_DOUBLE_EQ(s.max, 4);
  PathMetrics m({{0, 0, 0}, {0.01, 0, 0}});
  m.add_step({0.004, 0, 0}, {0.005, 0.001, 0});   // 1 mm off the line
  m.add_step({0.010, 0, 0}, {0.007, -0.003, 0});  // 3 mm off
  EXPECT_NEAR(m.path_error().mean, 0.002, 1e-15);
  EXPECT_NEAR(m.path_error().max, 0.003, 1e-15);
  EXPECT_NEAR(m.lag(0).mean, 0.002, 1e-15);  // |0.004-0.005|, |0.010-0.007|
  EXPECT_NEAR(m.lag(1).mean, 0.002, 1e-15);
  m.add_step_result({0.004, 0, 0}, {0.0045, 0, 0.002});
  EXPECT_NEAR(m.step_result(0).mean, 0.0005, 1e-15);
  EXPECT_NEAR(m.step_result(2).mean, 0.002, 1e-15);
  WaypointResult a, b;
  a.goal = {0, 0, 0}, a.pom = {0.0003, 0.0004, 0};
  b.goal = {0, 0, 0}, b.pom = {0, 0, 0.001};
  a.index = 0, b.index = 7;
  EXPECT_NEAR(PathMetrics::waypoint_error({a, b}).mean, 0.00075, 1e-15);
  EXPECT_NEAR(PathMetrics::waypoint_error({a, b}, {7, 7, 3}).mean, 0.001, 1e-15);  // b only, once
  EXPECT_EQ(PathMetrics::waypoint_error({a, b}, {}).count, 0);
}

// A hand whose POM moves by `gain` times what J^+ asked for (here in mm, one actuator per axis):
// Algorithm 2 along a straight 2 mm stroke, waypoints every 0.5 mm, tolerance 0.75 mm. By hand:
// - step 0, POM at 0: waypoints 0 (error 0) and 0.5 (error 0.5) are within the tolerance, the
//   goal is 1.0; the POM ends at 0.5.  step 1: 1.0 left at 0.5, goal 1.5, POM to 1.0.
//   step 2: 1.5 left at 0.5, goal 2.0, POM to 1.5.  step 3: 2.0 is within 0.5: done.
// - lag (goal chosen vs the POM before): 1, 1, 1 and, on the final step, the goal still held
//   (2.0) against the POM there (1.5): 0.5. Mean 0.875 mm; never below the tolerance while the
//   follower moves.
// - step_result (goal aimed at vs the POM after): 0.5 on each of the 3 moves. Mean 0.5 mm, below
//   the tolerance.
// - waypoint error, every waypoint: 0, 0.5, 0.5, 0.5, 0.5 (mean 0.4 mm); at the stroke's two
//   ends (its defining points): 0 and 0.5 (mean 0.25 mm).
// - path error: the POM is on the line throughout: 0.
TEST(Metrics, BothStepwiseReadingsAndBothWaypointErrorsOnAHandMadePath) {
  const double mm = 1e-3, gain = 0.5;
  std::vector<int> ends;
  const Path path = resample({{0, 0, 0}, {2 * mm, 0, 0}}, 0.5 * mm, &ends);
  ASSERT_EQ(path.size(), 5u);
  ASSERT_EQ(ends, (std::vector<int>{0, 4}));
  FollowerSettings s;
  s.tolerance = 0.75 * mm;
  s.max_actuator_step = 1.0;
  PathFollower f(Eigen::Matrix3d::Identity(), path, s);
  PathMetrics m(path);
  Eigen::Vector3d pom = Eigen::Vector3d::Zero();
  std::optional<Eigen::Vector3d> aimed;
  for (int step = 0; step < 10 && !f.done(); ++step) {
    const FollowStep st = f.step(pom);
    m.add_step(st.goal, pom);
    if (f.done()) break;
    pom += gain * st.du;  // the hand moves
    m.add_step_result(st.goal, pom);
  }
  ASSERT_TRUE(f.done());
  EXPECT_EQ(m.lag(0).count, 4);
  EXPECT_NEAR(m.lag(0).mean, 0.875 * mm, 1e-12);
  EXPECT_NEAR(m.lag(1).mean, 0.0, 1e-15);
  EXPECT_EQ(m.step_result(0).count, 3);
  EXPECT_NEAR(m.step_result(0).mean, 0.5 * mm, 1e-12);
  EXPECT_NEAR(m.step_result(0).std, 0.0, 1e-12);
  EXPECT_NEAR(PathMetrics::waypoint_error(f.results()).mean, 0.4 * mm, 1e-12);
  EXPECT_NEAR(PathMetrics::waypoint_error(f.results(), ends).mean, 0.25 * mm, 1e-12);
  EXPECT_NEAR(m.path_error().max, 0.0, 1e-15);
  EXPECT_EQ(f.waypoints_reached(), 5);
}

// The grip guard holds the depth free: a waypoint within the tolerance in x-y but not in 3-D is
// reached "in x-y only".
TEST(Metrics, WaypointsReachedInXYOnlyAreCountedApart) {
  const double mm = 1e-3;
  FollowerSettings s;
  s.tolerance = 0.2 * mm;
  s.grip_floor = 0.2;
  PathFollower f(Eigen::Matrix3d::Identity(), {{0.1 * mm, 0, 0}, {0.1 * mm, 0, 0.5 * mm}}, s);
  // A slack tendon (0.05 N m under the floor): the POM 0.1 mm away in x-y and 0.5 mm in depth
  // from the second waypoint.
  f.step(Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.3, 0.05, 0.3));
  ASSERT_EQ(f.results().size(), 2u);
  EXPECT_TRUE(f.results()[0].reached);
  EXPECT_FALSE(f.results()[0].xy_only);  // 0.1 mm away in 3-D too
  EXPECT_TRUE(f.results()[1].reached);
  EXPECT_TRUE(f.results()[1].xy_only);
}

}  // namespace
}  // namespace ijpf::control
