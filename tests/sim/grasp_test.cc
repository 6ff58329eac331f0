// Grasps on the twin (issue 3, acceptance 2 in part). The hand is mounted palm up (camera in the
// palm looking up at the object's tag, as on the paper's hand): gravity along -z of the palm.
#include <gtest/gtest.h>

#include <cmath>

#include "ijpf/filter/rng.h"
#include "ijpf/sim/grasp.h"
#include "ijpf/sim/twin_jacobian.h"

namespace ijpf::sim {
namespace {

const std::string kUrdf = IJPF_SOURCE_DIR "/urdf/model_o.urdf";
const std::string kObjects = IJPF_SOURCE_DIR "/urdf/objects/";

WorldSettings palm_up() {
  WorldSettings s;
  s.gravity_P = Eigen::Vector3d(0, 0, -9.81);
  return s;
}

// Nothing holds the object but contact: with open fingers it falls freely, z(t) = z0 - g t^2 / 2.
TEST(Grasp, AnObjectNotGraspedFallsFreely) {
  const HandModel model = load_hand_model(kUrdf);
  const ObjectModel cyl = load_object_model(kObjects + "yellow_cylinder.urdf");
  HandWorld world(model, palm_up());
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0, 0, 0.10);
  world.add_object(cyl, X, false);
  world.step(100);  // 0.1 s: 49 mm, before the bottom (38.5 mm below the centre) reaches the palm
  const double t = world.time();
  EXPECT_NEAR(world.object_pose().translation().z(), 0.10 - 0.5 * 9.81 * t * t, 0.01 * 0.5 * 9.81 * t * t);
  EXPECT_TRUE(world.object_contacts().empty());
}

// Every object of the paper (and the pear with its waist and neck joined), with the hand mounted palm up (gravity toward the palm, the
// default) and turned over (gravity away from it). For each: the grasp is established
// automatically and is a fingertip grasp; each +-0.02 rad move of a single actuator moves the POM
// by at least 0.2 mm (but see kLowMobility); the 3 x 3 position Jacobian from those moves has
// full rank with condition number <= 50; the grasp holds through 500 random moves of every
// actuator in +-0.02 rad around the grasp (0.12 s each, 60 s simulated) with all three
// fingertips in contact after every move; and back at the grasp's actuator positions the object
// is within 1 mm and 2 degrees of where it started.
struct Case {
  const char* object;
  double gravity_z;  // m/s^2 along the palm normal
};
void PrintTo(const Case& c, std::ostream* os) { *os << c.object << ", gravity " << c.gravity_z; }

class GraspHolds : public ::testing::TestWithParam<Case> {};

TEST_P(GraspHolds, ThroughFiveHundredRandomMoves) {
  const HandModel model = load_hand_model(kUrdf);
  const ObjectModel object = load_object_model(kObjects + GetParam().object + ".urdf");
  WorldSettings ws;
  ws.gravity_P = Eigen::Vector3d(0, 0, GetParam().gravity_z);
  HandWorld world(model, ws);
  const GraspResult g = establish_grasp(world, object, default_placement(object));
  ASSERT_TRUE(g.ok) << g.failure;
  // Let go of by the hand that placed it, the object settles into the fingertips under gravity:
  // at most a couple of millimetres, never a fall.
  EXPECT_LT(g.release_shift, 0.002);

  // (Returns a vector, not Eigen's view into a temporary pose.)
  auto move_to = [&](const std::vector<double>& goals) -> Eigen::Vector3d {
    for (std::size_t t = 0; t < goals.size(); ++t) world.set_servo_goal(static_cast<int>(t), goals[t]);
    world.step(120);
    return world.pom_pose().translation();
  };
  // Single-actuator moves of +-0.02 rad; their central differences are the Jacobian.
  const Eigen::Vector3d at_grasp = move_to(g.servo_goals);
  Eigen::Matrix3d J;
  double smallest = 1.0;
  for (int a = 0; a < 3; ++a) {
    std::vector<double> plus = g.servo_goals, minus = g.servo_goals;
    plus[a] += 0.02;
    minus[a] -= 0.02;
    const Eigen::Vector3d p = move_to(plus);
    move_to(g.servo_goals);
    const Eigen::Vector3d m = move_to(minus);
    move_to(g.servo_goals);
    smallest = std::min({smallest, (p - at_grasp).norm(), (m - at_grasp).norm()});
    J.col(a) = (p - m) / 0.04;
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(J);
  const double cond = svd.singularValues()(0) / svd.singularValues()(2);
  std::printf("%s, gravity %+.2f: columns %.1f %.1f %.1f mm/rad, condition %.1f, smallest move %.3f mm\n",
              GetParam().object, GetParam().gravity_z, 1e3 * J.col(0).norm(), 1e3 * J.col(1).norm(),
              1e3 * J.col(2).norm(), cond, 1e3 * smallest);
  EXPECT_LE(cond, 50.0);
  EXPECT_GE(smallest, 0.0002);
  // Smoothness (acceptance 3): the Jacobians from +-0.01 and +-0.02 rad moves agree within 25%
  // (relative Frobenius norm of the position rows). Stick-slip at the contacts breaks this first.
  {
    const TwinJacobian j1 = measure_twin_jacobian(world, g.servo_goals, 0.01, 0.3);
    const TwinJacobian j2 = measure_twin_jacobian(world, g.servo_goals, 0.02, 0.3);
    const double rel = (j1.J.topRows(3) - j2.J.topRows(3)).norm() / j2.J.topRows(3).norm();
    std::printf("%s, gravity %+.2f: +-0.01 against +-0.02 rad Jacobians differ by %.3f\n",
                GetParam().object, GetParam().gravity_z, rel);
    EXPECT_LE(rel, 0.25);
  }
  world.step(500);
  const Eigen::Isometry3d start = world.object_pose();
  filter::Rng rng(3);
  int lost = 0;
  for (int k = 0; k < 500; ++k) {
    std::vector<double> goals = g.servo_goals;
    for (double& x : goals) x += 0.02 * (2 * rng.uniform() - 1);
    move_to(goals);
    const std::vector<int> touching = world.object_contacts();
    int tips = 0;
    for (const Tendon& t : model.tendons)
      tips += std::binary_search(touching.begin(), touching.end(),
                                 model.joints[t.pulleys.back().joint].child_link);
    lost += tips < 3;
  }
  EXPECT_EQ(lost, 0);
  move_to(g.servo_goals);
  world.step(500);
  const Eigen::Isometry3d end = world.object_pose();
  EXPECT_LT((end.translation() - start.translation()).norm(), 0.001);
  EXPECT_LT(Eigen::AngleAxisd(start.linear().transpose() * end.linear()).angle(), 2 * M_PI / 180);
}

std::vector<Case> all_cases() {
  std::vector<Case> cases;
  for (double g : {-9.81, 9.81})
    for (const char* o : {"yellow_cylinder", "blue_oval", "red_hexagon", "white_cuboid",
                          "blue_prism", "yellow_pear", "brush", "green_cube",
                          "yellow_pear_joined"})  // its waist and neck one convex shape
      cases.push_back({o, g});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Objects, GraspHolds, ::testing::ValuesIn(all_cases()),
                         [](const auto& info) {
                           return std::string(info.param.object) +
                                  (info.param.gravity_z < 0 ? "_palm_up" : "_turned_over");
                         });

}  // namespace
}  // namespace ijpf::sim

namespace ijpf::sim {
namespace {

// Issue 3, acceptance 3. Repeatability: the same moves from the same grasp give the same POM path
// (within 0.01 mm). The twin's Jacobian has full rank and its pseudoinverse inverts it.
// (Smoothness is checked for every object in GraspHolds.)
TEST(GraspQuality, RepeatableWithAFullRankJacobianOnTheCylinder) {
  const HandModel model = load_hand_model(kUrdf);
  const ObjectModel object = load_object_model(kObjects + "yellow_cylinder.urdf");
  WorldSettings ws;
  ws.gravity_P = Eigen::Vector3d(0, 0, -9.81);
  HandWorld a(model, ws), b(model, ws);
  const GraspResult ga = establish_grasp(a, object, default_placement(object));
  const GraspResult gb = establish_grasp(b, object, default_placement(object));
  ASSERT_TRUE(ga.ok && gb.ok) << ga.failure << gb.failure;
  filter::Rng rng(5);
  double worst = 0.0;
  for (int k = 0; k < 50; ++k) {
    for (int t = 0; t < 3; ++t) {
      const double goal = ga.servo_goals[t] + 0.02 * (2 * rng.uniform() - 1);
      a.set_servo_goal(t, goal);
      b.set_servo_goal(t, goal);
    }
    a.step(120);
    b.step(120);
    worst = std::max(worst, (a.pom_pose().translation() - b.pom_pose().translation()).norm());
  }
  EXPECT_LT(worst, 1e-5);

  const TwinJacobian j1 = measure_twin_jacobian(a, ga.servo_goals, 0.01, 0.3);
  const TwinJacobian j2 = measure_twin_jacobian(a, ga.servo_goals, 0.02, 0.3);
  const double rel = (j1.J.topRows(3) - j2.J.topRows(3)).norm() / j2.J.topRows(3).norm();
  std::printf("cylinder: condition %.2f (+-0.01) and %.2f (+-0.02); relative difference %.3f\n",
              j1.condition_position, j2.condition_position, rel);
  EXPECT_LE(rel, 0.25);
  EXPECT_LE(j2.condition_position, 50.0);
  // The pseudoinverse inverts the position rows (full rank, 3 x 3).
  EXPECT_LT((j2.jinv_position * j2.J.topRows(3) - Eigen::Matrix3d::Identity()).norm(), 1e-9);
}

}  // namespace
}  // namespace ijpf::sim
