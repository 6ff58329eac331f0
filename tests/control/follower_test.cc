// Algorithm 2 (issue 5) on a linear hand-object system p = p0 + J u, where what the follower
// should do is known exactly: with J^+ = J^-1 one step reaches a waypoint in reach, with
// J^+ = a J^-1 the error shrinks by (1 - a) a step.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

#include "ijpf/control/follower.h"
#include "ijpf/control/metrics.h"
#include "ijpf/control/path.h"

namespace ijpf::control {
namespace {

const Eigen::Matrix3d kJ = (Eigen::Matrix3d() << 0.016, -0.004, 0.002,   // m per rad
                                                 0.003, 0.012, -0.005,
                                                 -0.002, 0.004, 0.010).finished();

struct Plant {
  Eigen::Vector3d p0 = Eigen::Vector3d(0.001, -0.002, 0.08);
  Eigen::Vector3d u = Eigen::Vector3d::Zero();
  Eigen::Vector3d pom() const { return p0 + kJ * u; }
};

TEST(Follower, ExactInverseReachesEachWaypointInOneStep) {
  Plant plant;
  Path wp = {plant.pom() + Eigen::Vector3d(0.002, 0, 0), plant.pom() + Eigen::Vector3d(0.002, 0.002, 0)};
  FollowerSettings s;
  s.tolerance = 1e-6;
  s.max_actuator_step = 1.0;  // no clamp here
  PathFollower f(kJ.inverse(), wp, s);
  int steps = 0;
  while (!f.done()) {
    const FollowStep st = f.step(plant.pom());
    plant.u += st.du;
    ++steps;
  }
  // One move per waypoint, plus the final step that finds the last one reached.
  EXPECT_EQ(steps, 3);
  EXPECT_EQ(f.waypoints_reached(), 2);
  EXPECT_LT((plant.pom() - wp.back()).norm(), 1e-12);
}

TEST(Follower, ScaledInverseConvergesGeometrically) {
  // J^+ = 0.6 J^-1: the error is multiplied by 0.4 each step. From 3 mm to under 0.1 mm takes
  // ceil(log(0.1 / 3) / log(0.4)) = 4 moves.
  Plant plant;
  const Eigen::Vector3d goal = plant.pom() + Eigen::Vector3d(0.0, 0.003, 0.0);
  FollowerSettings s;
  s.tolerance = 1e-4;
  s.max_actuator_step = 1.0;
  PathFollower f(0.6 * kJ.inverse(), {goal}, s);
  int moves = 0;
  for (;;) {
    const FollowStep st = f.step(plant.pom());
    if (st.status == FollowStatus::kDone) break;
    plant.u += st.du;
    ++moves;
  }
  EXPECT_EQ(moves, static_cast<int>(std::ceil(std::log(0.1 / 3) / std::log(0.4))));
}

TEST(Follower, LargeMovesAreScaledDownKeepingTheirDirection) {
  Plant plant;
  const Eigen::Vector3d goal = plant.pom() + Eigen::Vector3d(0.01, 0.0, 0.0);
  FollowerSettings s;
  s.max_actuator_step = 0.02;
  PathFollower f(kJ.inverse(), {goal}, s);
  const FollowStep st = f.step(plant.pom());
  const Eigen::Vector3d full = kJ.inverse() * (goal - plant.pom());
  EXPECT_NEAR(st.du.cwiseAbs().maxCoeff(), 0.02, 1e-15);
  EXPECT_LT((st.du.normalized() - full.normalized()).norm(), 1e-12);
}

TEST(Follower, HoldsStillWhileTheTagIsLostThenResumesOrStops) {
  Plant plant;
  FollowerSettings s;
  s.max_lost_steps = 3;
  PathFollower f(kJ.inverse(), {plant.pom() + Eigen::Vector3d(0.003, 0, 0)}, s);
  for (int k = 0; k < 3; ++k) {
    const FollowStep st = f.step(std::nullopt);
    EXPECT_EQ(st.status, FollowStatus::kWaiting);
    EXPECT_EQ(st.du.norm(), 0.0);
  }
  EXPECT_EQ(f.step(plant.pom()).status, FollowStatus::kMoving);  // back: resumes
  for (int k = 0; k < 3; ++k) f.step(std::nullopt);
  EXPECT_EQ(f.step(std::nullopt).status, FollowStatus::kTagLost);
  EXPECT_TRUE(f.done());
  EXPECT_EQ(f.step(plant.pom()).status, FollowStatus::kTagLost);  // stays stopped
}

TEST(Follower, GivesUpAWaypointAfterItsStepsAndSaysSo) {
  Plant plant;
  FollowerSettings s;
  s.max_steps_per_waypoint = 5;
  // A J^+ that moves nothing: no waypoint can be reached.
  PathFollower f(Eigen::Matrix3d::Zero(), {plant.pom() + Eigen::Vector3d(0.003, 0, 0)}, s);
  int steps = 0;
  while (!f.done()) f.step(plant.pom()), ++steps;
  EXPECT_EQ(steps, 6);
  ASSERT_EQ(f.results().size(), 1u);
  EXPECT_FALSE(f.results()[0].reached);
  EXPECT_EQ(f.waypoints_reached(), 0);
}

// Section IV-D's waypoint error at segment ends has a floor that Algorithm 2's tolerance sets and
// no J^+ removes (issue 19, acceptance 1 asks for 0.30 mm on the ICRA rows at the paper's 1 mm
// tolerance and 0.5 mm spacing). With the exact inverse on a noise-free plant, each step lands on
// its goal; line 2 then passes over every further waypoint within the tolerance of where the POM
// stands, each recorded at its distance from there, and aims at the first one farther away. That
// walk is done here by geometry alone, apart from the follower, and the follower must record
// exactly its distances. The letters are the scenario files' (10 mm tall), started on their
// first waypoint (a run starts at the shape's centre, which can only add error at the first).
// At 0.5 mm spacing a waypoint two spacings ahead on a straight stroke is exactly 1 mm away, on
// the tolerance itself: round-off (or, on a hand, noise) decides whether it is passed over (at
// 1 mm) or aimed at (then 0). Both sides are walked, with the tolerance 1 um either side of 1 mm.
TEST(Follower, TheSegmentEndErrorAtThePapersToleranceHasAFloorNoJinvRemoves) {
  const double spacing = 0.5e-3;
  double floor_mm[2] = {0, 0};
  for (int side = 0; side < 2; ++side) {
    const double tolerance = side == 0 ? 0.999e-3 : 1.001e-3;
    double sum = 0;
    int count = 0;
    for (const char* letter : {"I", "C", "R", "A"}) {
      std::vector<int> defining;
      Path wp = resample(relative_to_start(text_path(letter, 0.010)), spacing, &defining);
      Plant plant;
      for (auto& w : wp) w += plant.pom();
      // The walk by geometry: where the POM stands, and each waypoint's distance when passed.
      std::vector<double> expected(wp.size());
      Eigen::Vector3d at = plant.pom();
      for (std::size_t i = 0; i < wp.size(); ++i) {
        if ((wp[i] - at).norm() > tolerance) at = wp[i];  // the step that aims at it lands on it
        expected[i] = (wp[i] - at).norm();
      }
      FollowerSettings s;
      s.tolerance = tolerance;
      s.max_actuator_step = 1.0;  // no clamp: every goal is in one step's reach
      PathFollower f(kJ.inverse(), wp, s);
      for (int k = 0; !f.done() && k < 10000; ++k) plant.u += f.step(plant.pom()).du;
      ASSERT_TRUE(f.done()) << letter;
      ASSERT_EQ(f.results().size(), wp.size()) << letter;
      EXPECT_EQ(f.waypoints_reached(), static_cast<int>(wp.size())) << letter;
      for (std::size_t i = 0; i < wp.size(); ++i)
        EXPECT_NEAR((f.results()[i].pom - f.results()[i].goal).norm(), expected[i], 1e-12) << letter << " waypoint " << i;
      const Summary at_ends = PathMetrics::waypoint_error(f.results(), defining);
      sum += at_ends.mean * at_ends.count;
      count += at_ends.count;
    }
    EXPECT_EQ(count, 28);  // the segment ends of I, C, R and A
    floor_mm[side] = 1e3 * sum / count;
  }
  RecordProperty("icra_segment_end_floor_mm_aimed", std::to_string(floor_mm[0]));
  RecordProperty("icra_segment_end_floor_mm_passed", std::to_string(floor_mm[1]));
  // 0.287 mm with the 1 mm waypoints aimed at, 0.357 with them passed over: the 0.30 asked is the
  // floor itself, for a perfect J^+ without noise. (The paper's 0.453 mm on the hand is over it.)
  EXPECT_GT(floor_mm[0], 0.25);
  EXPECT_GT(floor_mm[1], 0.30);
  EXPECT_LT(floor_mm[1], 0.453);
}

// settle_tolerance, an addition to Algorithm 2: at the waypoints given to settle_at the follower
// does not pass over but steers until within it. With J^+ = 0.6 J^-1 (each step leaves 40% of
// the way) on the ICRA letters at the paper's settings, every segment end is then reached within
// 0.1 mm and every other waypoint within 1 mm, while without it the segment ends are cut by more.
TEST(Follower, SettlingAtTheSegmentEndsDrawsTheCornersToItsTolerance) {
  for (const char* letter : {"I", "C", "R", "A"}) {
    std::vector<int> defining;
    Path wp = resample(relative_to_start(text_path(letter, 0.010)), 0.5e-3, &defining);
    double mean_at_ends[2] = {0, 0};
    for (int settle = 0; settle < 2; ++settle) {
      Plant plant;
      Path shifted = wp;
      for (auto& w : shifted) w += plant.pom();
      FollowerSettings s;
      s.tolerance = 1e-3;
      s.max_actuator_step = 1.0;
      if (settle) s.settle_tolerance = 0.1e-3;
      PathFollower f(0.6 * kJ.inverse(), shifted, s);
      if (settle) f.settle_at(defining);
      for (int k = 0; !f.done() && k < 10000; ++k) plant.u += f.step(plant.pom()).du;
      ASSERT_EQ(f.waypoints_reached(), static_cast<int>(wp.size())) << letter;
      std::vector<char> is_end(wp.size(), 0);
      for (int i : defining) is_end[i] = 1;
      for (const WaypointResult& r : f.results()) {
        const double e = (r.pom - r.goal).norm();
        EXPECT_LE(e, settle && is_end[r.index] ? 0.1e-3 : 1e-3) << letter << " waypoint " << r.index;
        EXPECT_DOUBLE_EQ(f.tolerance_at(r.index), settle && is_end[r.index] ? 0.1e-3 : 1e-3);
      }
      mean_at_ends[settle] = PathMetrics::waypoint_error(f.results(), defining).mean;
    }
    EXPECT_GT(mean_at_ends[0], 0.1e-3) << letter;  // cut corners without it
    EXPECT_LT(mean_at_ends[1], mean_at_ends[0]) << letter;
  }
  // Refused: a settle tolerance over the tolerance; settle points without one, or out of range.
  FollowerSettings wide;
  wide.settle_tolerance = 2e-3;
  EXPECT_THROW(PathFollower(kJ.inverse(), {Eigen::Vector3d::Zero()}, wide), std::invalid_argument);
  PathFollower off(kJ.inverse(), {Eigen::Vector3d::Zero()}, {});
  EXPECT_THROW(off.settle_at({0}), std::invalid_argument);
  FollowerSettings tight;
  tight.settle_tolerance = 0.1e-3;
  PathFollower f(kJ.inverse(), {Eigen::Vector3d::Zero(), Eigen::Vector3d(1e-3, 0, 0)}, tight);
  EXPECT_THROW(f.settle_at({2}), std::invalid_argument);
  EXPECT_THROW(f.settle_at({-1}), std::invalid_argument);
}

TEST(Follower, BadInputIsAnError) {
  EXPECT_THROW(PathFollower(Eigen::MatrixXd::Zero(3, 4), {Eigen::Vector3d::Zero()}, {}), std::invalid_argument);
  Eigen::Matrix3d nan = kJ.inverse();
  nan(1, 1) = NAN;
  EXPECT_THROW(PathFollower(nan, {Eigen::Vector3d::Zero()}, {}), std::invalid_argument);
  EXPECT_THROW(PathFollower(kJ.inverse(), {}, {}), std::invalid_argument);
  // A six-column J^+ steers the position with its first three columns.
  Eigen::MatrixXd six = Eigen::MatrixXd::Random(3, 6);
  PathFollower f6(six, {Eigen::Vector3d(0.001, 0, 0)}, {});
  EXPECT_TRUE(f6.command(Eigen::Vector3d(1, 2, 3)).isApprox(six.leftCols(3) * Eigen::Vector3d(1, 2, 3)));
}

// The grip guard's lines: loads that rise with each actuator's angle (N m), a 3 mm line of 12
// waypoints from the plant's start, and what the loads and the depth did along it.
Eigen::Vector3d line_loads(const Eigen::Vector3d& u) { return Eigen::Vector3d(0.5 * (0.4 + u.array())); }
struct LineRun {
  int reached = 0;
  double least = INFINITY, most = 0, depth = 0;
};
LineRun follow_line(const Eigen::Vector3d& dir, const FollowerSettings& s) {
  Plant plant;
  Path wp;
  for (int i = 1; i <= 12; ++i) wp.push_back(plant.pom() + 0.00025 * i * dir);
  PathFollower f(kJ.inverse(), wp, s);
  LineRun r;
  for (int n = 0; n < 2000 && !f.done(); ++n) {
    const FollowStep st = f.step(plant.pom(), line_loads(plant.u));
    plant.u += st.du;
    r.least = std::min(r.least, line_loads(plant.u).minCoeff());
    r.most = std::max(r.most, line_loads(plant.u).maxCoeff());
    r.depth = std::max(r.depth, std::abs(plant.pom().z() - plant.p0.z()));
  }
  r.reached = f.waypoints_reached();
  return r;
}
// Of 16 x-y directions, the one in which equation 10 moves one actuator fastest: winding it in
// (sense +1) or letting it out (-1).
Eigen::Vector3d fastest_line(double sense) {
  Eigen::Vector3d dir = Eigen::Vector3d::UnitX();
  double best = 0;
  for (int k = 0; k < 16; ++k) {
    const Eigen::Vector3d d(std::cos(k * M_PI / 8), std::sin(k * M_PI / 8), 0);
    const double m = sense > 0 ? (kJ.inverse() * d).maxCoeff() : -(kJ.inverse() * d).minCoeff();
    if (m > best) best = m, dir = d;
  }
  return dir;
}

// The grip guard on the linear plant with tendon loads that grow as each actuator winds in,
// tau_i = 0.5 N m/rad * (0.4 rad + u_i). Along an x-y line on which equation 10 (holding z)
// unwinds one actuator until its load is far under the floor, the guard keeps every load within
// one step's worth (0.5 * max_actuator_step) of the floor, still reaches every waypoint in x
// and y, and pays for it in z only: it moves the POM along J's image of J^+'s z column. (The
// line is 3 mm: farther on, the free direction that holds the slackest lets out another
// actuator, the thumb, until it is under the floor too, and the guard holds the slackest.)
TEST(Follower, GripGuardHoldsTheSlackestTendonAndGivesWayInDepth) {
  FollowerSettings s;
  s.tolerance = 1e-4;
  s.grip_floor = 0.15;
  const Eigen::Vector3d dir = fastest_line(-1);  // equation 10 unwinds an actuator fastest along it
  FollowerSettings off = s;
  off.grip_floor = 0;
  const LineRun unguarded = follow_line(dir, off), guarded = follow_line(dir, s);
  EXPECT_EQ(unguarded.reached, 12);
  ASSERT_LT(unguarded.least, s.grip_floor - 0.05) << "the line must take equation 10 well under the floor";
  EXPECT_LT(unguarded.depth, 1e-6);
  EXPECT_EQ(guarded.reached, 12);
  EXPECT_GE(guarded.least, s.grip_floor - 0.5 * s.max_actuator_step - 1e-9);
  EXPECT_GT(guarded.depth, 1e-4);

  // One gripping step: the x-y part of the POM's move is along the x-y error, the rest along z.
  Plant plant;
  PathFollower f(kJ.inverse(), {plant.pom() + Eigen::Vector3d(0.0001, -0.00008, 0.00005)}, s);
  const FollowStep st = f.step(plant.pom(), Eigen::Vector3d(0.3, 0.1, 0.3));
  ASSERT_TRUE(st.grip);
  const Eigen::Vector3d moved = kJ * st.du;
  EXPECT_NEAR(moved.head<2>().normalized().dot(Eigen::Vector2d(0.0001, -0.00008).normalized()), 1.0, 1e-9);
  EXPECT_GE(st.du[1], 0.0);  // the slackest does not let out
  // With every load above the floor: equation 10 exactly.
  PathFollower g(kJ.inverse(), {plant.pom() + Eigen::Vector3d(0.0001, -0.00008, 0.00005)}, s);
  const FollowStep plain = g.step(plant.pom(), Eigen::Vector3d(0.3, 0.2, 0.3));
  EXPECT_FALSE(plain.grip);
  EXPECT_TRUE(plain.du.isApprox(kJ.inverse() * Eigen::Vector3d(0.0001, -0.00008, 0.00005)));
  // The guard needs a load per actuator.
  EXPECT_THROW(g.step(plant.pom(), Eigen::Vector2d(0.3, 0.3)), std::invalid_argument);
  EXPECT_THROW(g.step(plant.pom()), std::invalid_argument);
}

// The grip guard's ceiling, the floor's mirror: on a line along which equation 10 winds one
// actuator fastest, its load (rising with its angle) goes over the ceiling; with the ceiling on,
// it stays within a step of it, x and y are still followed, and the depth gives way instead.
TEST(Follower, GripCeilingStopsTheTightestTendonWindingOnAndGivesWayInDepth) {
  FollowerSettings s;
  s.tolerance = 1e-4;
  s.grip_ceiling = 0.25;
  const Eigen::Vector3d dir = fastest_line(+1);  // equation 10 winds an actuator in fastest along it
  FollowerSettings off = s;
  off.grip_ceiling = 0;
  const LineRun unguarded = follow_line(dir, off), guarded = follow_line(dir, s);
  EXPECT_EQ(unguarded.reached, 12);
  ASSERT_GT(unguarded.most, s.grip_ceiling + 0.05) << "the line must take equation 10 well over the ceiling";
  EXPECT_LT(unguarded.depth, 1e-6);
  EXPECT_EQ(guarded.reached, 12);
  EXPECT_LE(guarded.most, s.grip_ceiling + 0.5 * s.max_actuator_step + 1e-9);
  EXPECT_GT(guarded.depth, 1e-4);

  // One step over the ceiling: the x-y part of the POM's move is along the x-y error, the rest
  // along z, and the tightest does not wind in.
  Plant plant;
  const Eigen::Vector3d error(0.0001, -0.00008, 0.00005);
  PathFollower f(kJ.inverse(), {plant.pom() + error}, s);
  const FollowStep st = f.step(plant.pom(), Eigen::Vector3d(0.2, 0.3, 0.1));
  ASSERT_TRUE(st.grip);
  const Eigen::Vector3d moved = kJ * st.du;
  EXPECT_NEAR(moved.head<2>().normalized().dot(error.head<2>().normalized()), 1.0, 1e-9);
  EXPECT_LE(st.du[1], 0.0);
  // Under it: equation 10 exactly.
  PathFollower g(kJ.inverse(), {plant.pom() + error}, s);
  const FollowStep plain = g.step(plant.pom(), Eigen::Vector3d(0.2, 0.24, 0.1));
  EXPECT_FALSE(plain.grip);
  EXPECT_TRUE(plain.du.isApprox(kJ.inverse() * error));
  // With one load under the floor and another over the ceiling, the floor comes first.
  FollowerSettings both = s;
  both.grip_floor = 0.15;
  PathFollower h(kJ.inverse(), {plant.pom() + error}, both);
  const FollowStep first = h.step(plant.pom(), Eigen::Vector3d(0.3, 0.1, 0.2));
  ASSERT_TRUE(first.grip);
  EXPECT_GE(first.du[1], 0.0);  // the slackest does not let out
  FollowerSettings floor_only = both;
  floor_only.grip_ceiling = 0;
  PathFollower k(kJ.inverse(), {plant.pom() + error}, floor_only);
  EXPECT_EQ(first.du, k.step(plant.pom(), Eigen::Vector3d(0.3, 0.1, 0.2)).du);
  // A ceiling at or under the floor, or negative, is refused.
  FollowerSettings low = both;
  low.grip_ceiling = 0.15;
  EXPECT_THROW(PathFollower(kJ.inverse(), {plant.pom()}, low), std::invalid_argument);
  low.grip_ceiling = -1;
  EXPECT_THROW(PathFollower(kJ.inverse(), {plant.pom()}, low), std::invalid_argument);
}

// The settle tests' follower: a 0.1 mm tolerance, 10 um at settle points, and a settle point
// `goal` followed by a waypoint 2 mm along x.
FollowerSettings settle_settings() {
  FollowerSettings s;
  s.tolerance = 1e-4;
  s.settle_tolerance = 1e-5;
  return s;
}
PathFollower settling_at(const Eigen::Vector3d& goal, const FollowerSettings& s) {
  PathFollower f(kJ.inverse(), {goal, goal + Eigen::Vector3d(0.002, 0, 0)}, s);
  f.settle_at({0});
  return f;
}

// The grip guard before settling: with an actuator load under the floor, a settle point is
// reached at the plain tolerance in x and y (the follower does not press a slack finger the last
// part of the way into a corner); with every load above it, at the settle tolerance.
TEST(Follower, UnderTheGripFloorASettlePointIsReachedAtThePlainTolerance) {
  FollowerSettings s = settle_settings();
  s.grip_floor = 0.15;
  const Plant plant;
  const Eigen::Vector3d slack(0.3, 0.1, 0.3), firm(0.3, 0.2, 0.3);
  // The POM 50 um from the point in x-y (inside the tolerance, outside the settle tolerance).
  const Eigen::Vector3d goal = plant.pom() + Eigen::Vector3d(0.00003, -0.00004, 0.0);
  const Eigen::Vector3d deep = plant.pom() - Eigen::Vector3d(0, 0, 0.0003);  // 300 um off in depth
  auto first = [&](const Eigen::Vector3d& loads, const Eigen::Vector3d& pom) {
    PathFollower f = settling_at(goal, s);
    const FollowStep st = f.step(pom, loads);
    return std::make_pair(st, f.results());
  };
  // Under the floor, with the depth (which the guard leaves free) 300 um off: reached.
  const auto [gripped, gripped_results] = first(slack, deep);
  EXPECT_EQ(gripped.status, FollowStatus::kReached);
  ASSERT_EQ(gripped_results.size(), 1u);
  EXPECT_TRUE(gripped_results[0].reached);
  EXPECT_TRUE(gripped_results[0].xy_only);
  EXPECT_EQ(gripped.waypoint, 1);
  // Above the floor, 50 um off in 3-D: short of the settle point, within the plain tolerance.
  const auto [firm_step, firm_results] = first(firm, plant.pom());
  EXPECT_EQ(firm_step.status, FollowStatus::kMoving);
  EXPECT_TRUE(firm_results.empty());
  EXPECT_EQ(firm_step.waypoint, 0);
  // And under the floor it is still held to the plain tolerance: 150 um off in x-y is short.
  const auto [far, far_results] = first(slack, goal - Eigen::Vector3d(0.00015, 0, 0));
  EXPECT_EQ(far.status, FollowStatus::kMoving);
  EXPECT_TRUE(far_results.empty());
}

// settle_max_steps: a settle point the POM cannot be drawn into (here the plant jams: the POM
// stays where it is whatever the actuators do) is held to the settle tolerance for that many
// steps, then reached at the plain tolerance; one outside the plain tolerance is not.
TEST(Follower, ASettlePointTheObjectJamsShortOfIsLeftAfterItsSteps) {
  FollowerSettings s = settle_settings();
  s.settle_max_steps = 7;
  const Plant jammed;
  auto steps_to_leave = [&](const Eigen::Vector3d& offset, bool* reached) {
    const Eigen::Vector3d goal = jammed.pom() + offset;
    PathFollower f = settling_at(goal, s);
    int moves = 0;
    while (f.results().empty() && moves < 100) {
      f.step(jammed.pom());
      if (f.results().empty()) ++moves;
    }
    *reached = !f.results().empty() && f.results()[0].reached;
    return moves;
  };
  bool reached = false;
  EXPECT_EQ(steps_to_leave(Eigen::Vector3d(0.00004, 0.00003, 0), &reached), 7);  // 50 um short
  EXPECT_TRUE(reached);
  // 150 um short: outside the plain tolerance, so given up only at max_steps_per_waypoint, not reached.
  EXPECT_EQ(steps_to_leave(Eigen::Vector3d(0.00015, 0, 0), &reached), s.max_steps_per_waypoint);
  EXPECT_FALSE(reached);
  FollowerSettings bad = s;
  bad.settle_max_steps = 0;
  EXPECT_THROW(PathFollower(kJ.inverse(), {jammed.pom()}, bad), std::invalid_argument);
}

}  // namespace
}  // namespace ijpf::control
