// The prior from the kinematic model (issue 5): symmetric where the hand is, independent of the
// thread count, and, against the twin, the measured inverse Jacobian of every object's grasp lies
// within the prior's +-2 std for at least 90% of its entries.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>

#include "ijpf/sim/grasp.h"
#include "ijpf/sim/kinematic_prior.h"
#include "ijpf/sim/twin_jacobian.h"

namespace ijpf::sim {
namespace {

const std::string kUrdf = IJPF_SOURCE_DIR "/urdf/model_o.urdf";

// The right and left fingers are mirror images about the palm's y-z plane, and so is the camera's
// view of a POM on that plane: with mirrored joint angles the right finger's column is the left
// finger's with x negated, and the thumb's column has no x.
TEST(KinematicPrior, MirrorSymmetricHandGivesMirroredColumns) {
  const HandModel hand = load_hand_model(kUrdf);
  std::vector<double> q(hand.joints.size(), 0.0);
  auto set = [&](const char* joint, double v) { q[hand.joint_index(joint)] = v; };
  set("thumb_proximal", 0.5), set("thumb_distal", 0.6);
  set("right_proximal", 0.4), set("right_distal", 0.7);
  set("left_proximal", 0.4), set("left_distal", 0.7);
  Eigen::MatrixXd J;
  ASSERT_TRUE(kinematic_jacobian(hand, q, Eigen::Vector3d(0, 0.005, 0.09), &J));
  const int thumb = 0, right = 1, left = 2;  // the tendons' order in the URDF
  ASSERT_EQ(hand.tendons[right].name, "right");
  EXPECT_NEAR(J(0, thumb), 0.0, 1e-12);
  EXPECT_NEAR(J(0, right), -J(0, left), 1e-12);
  EXPECT_NEAR(J(1, right), J(1, left), 1e-12);
  EXPECT_NEAR(J(2, right), J(2, left), 1e-12);
  // Columns of the size the twin shows (a few mm to a few tens of mm per actuator rad).
  for (int a = 0; a < 3; ++a) {
    EXPECT_GT(J.col(a).head(3).norm(), 0.001);
    EXPECT_LT(J.col(a).head(3).norm(), 0.2);
  }
}

TEST(KinematicPrior, SameBitsWithOneOrTwoThreads) {
  const HandModel hand = load_hand_model(kUrdf);
  PriorSettings s;
  s.samples = 20000;
  s.threads = 1;
  const filter::Prior a = make_kinematic_prior(hand, s);
  s.threads = 2;
  const filter::Prior b = make_kinematic_prior(hand, s);
  EXPECT_EQ(a.mean, b.mean);
  EXPECT_EQ(a.std, b.std);
  EXPECT_EQ(a.samples, 20000);
  EXPECT_THROW(make_kinematic_prior(hand, [] { PriorSettings p; p.pose_dims = 4; return p; }()),
               std::invalid_argument);
}

// Issue 5, acceptance 4 (the figure for all 8 objects and both mountings is in BENCHMARKS.md).
TEST(KinematicPrior, HoldsTheTwinsInverseJacobians) {
  const HandModel hand = load_hand_model(kUrdf);
  PriorSettings s;
  s.samples = 100000;
  const filter::Prior prior = make_kinematic_prior(hand, s);
  int inside = 0, total = 0;
  for (const char* name : {"yellow_cylinder", "blue_oval", "red_hexagon", "white_cuboid",
                           "blue_prism", "yellow_pear", "brush", "green_cube"}) {
    const ObjectModel object = load_object_model(IJPF_SOURCE_DIR "/urdf/objects/" + std::string(name) + ".urdf");
    HandWorld world(hand, WorldSettings{});
    GraspSettings grip;
    grip.holding_tension = 50;  // the shipped scenarios' grasp.holding_tension_n
    const GraspResult g = establish_grasp(world, object, default_placement(object), grip);
    ASSERT_TRUE(g.ok) << name << ": " << g.failure;
    const TwinJacobian tj = measure_twin_jacobian(world, g.servo_goals, 0.02, 0.15);
    // The twin measures in the palm frame; the camera's axes are the palm's (model_o.urdf).
    const Eigen::Matrix3d jinv = tj.J.topRows(3).inverse();
    int here = 0;
    for (int a = 0; a < 3; ++a)
      for (int j = 0; j < 3; ++j)
        here += std::abs(jinv(a, j) - prior.mean(a, j)) <= 2 * prior.std(a, j);
    std::printf("%s: %d of 9 entries within +-2 std\n", name, here);
    inside += here;
    total += 9;
  }
  EXPECT_GE(inside, 0.9 * total);
}

// data/model_o_prior.json is committed (1 KB, what scenarios name); it must be what `ijpf prior`
// makes from the hand description today, so a change to the URDF cannot leave it stale.
TEST(KinematicPrior, TheCommittedPriorIsCurrent) {
  const HandModel hand = load_hand_model(kUrdf);
  const filter::Prior committed = filter::load_prior(IJPF_SOURCE_DIR "/data/model_o_prior.json");
  PriorSettings s;  // the defaults `ijpf prior` uses: 500,000 samples, seed 1
  const filter::Prior fresh = make_kinematic_prior(hand, s);
  ASSERT_EQ(committed.samples, fresh.samples);
  EXPECT_LT((committed.mean - fresh.mean).cwiseAbs().maxCoeff(), 1e-9)
      << "data/model_o_prior.json is stale: rerun build/scenarios/ijpf prior --out data/model_o_prior.json";
  EXPECT_LT((committed.std - fresh.std).cwiseAbs().maxCoeff(), 1e-9);
}

}  // namespace
}  // namespace ijpf::sim
