// Grasps on the twin (issue 3, acceptance 2 in part). The hand is mounted palm up (camera in the
// palm looking up at the object's tag, as on the paper's hand): gravity along -z of the palm.
#include <gtest/gtest.h>

#include <cmath>

#include "ijpf/filter/rng.h"
#include "ijpf/sim/grasp.h"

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

// The objects the twin grasps well today. For each: the grasp is established automatically and
// is a fingertip grasp; it holds through 500 random moves of every actuator in +-0.02 rad around
// the grasp (0.12 s each, 60 s simulated) with all three fingertips in contact after every move;
// and back at the grasp's actuator positions the object is within 1 mm and 2 degrees of where
// it started. Its 3 x 3 position Jacobian has full rank with condition number <= 50.
class GraspHolds : public ::testing::TestWithParam<const char*> {};

TEST_P(GraspHolds, ThroughFiveHundredRandomMoves) {
  const HandModel model = load_hand_model(kUrdf);
  const ObjectModel object = load_object_model(kObjects + GetParam() + ".urdf");
  HandWorld world(model, palm_up());
  const GraspResult g = establish_grasp(world, object, default_placement(object));
  ASSERT_TRUE(g.ok) << g.failure;
  EXPECT_LT(g.release_shift, 0.001);

  auto move_to = [&](const std::vector<double>& goals) {
    for (std::size_t t = 0; t < goals.size(); ++t) world.set_servo_goal(static_cast<int>(t), goals[t]);
    world.step(120);
    return world.pom_pose().translation();
  };
  // Central differences of +-0.02 rad per actuator.
  Eigen::Matrix3d J;
  for (int a = 0; a < 3; ++a) {
    std::vector<double> plus = g.servo_goals, minus = g.servo_goals;
    plus[a] += 0.02;
    minus[a] -= 0.02;
    J.col(a) = (move_to(plus) - move_to(minus)) / 0.04;
  }
  move_to(g.servo_goals);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(J);
  const double cond = svd.singularValues()(0) / svd.singularValues()(2);
  std::printf("%s: Jacobian columns %.1f %.1f %.1f mm/rad, condition %.1f\n", GetParam(),
              1e3 * J.col(0).norm(), 1e3 * J.col(1).norm(), 1e3 * J.col(2).norm(), cond);
  EXPECT_LE(cond, 50.0);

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

INSTANTIATE_TEST_SUITE_P(Objects, GraspHolds,
                         ::testing::Values("yellow_cylinder", "blue_oval", "red_hexagon",
                                           "blue_prism", "green_cube"),
                         [](const auto& info) { return std::string(info.param); });

}  // namespace
}  // namespace ijpf::sim
