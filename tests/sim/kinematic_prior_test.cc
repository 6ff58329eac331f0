// The prior from the kinematic model (issue 5): symmetric where the hand is, independent of the
// thread count, current with the URDF, and, against the twin, the model behind it moves the POM
// as the twin does at every object's grasp, a check that a wrong J^+ and a wrong prior fail.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "ijpf/filter/prior.h"
#include "ijpf/sim/grasp.h"
#include "ijpf/sim/kinematic_prior.h"
#include "ijpf/sim/renderer.h"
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

// How one Jacobian's columns (one per actuator) agree with another's: the largest angle between
// corresponding columns and the range of their length ratios.
struct Agreement {
  double worst_angle = 0;  // rad
  double min_ratio = 1e9, max_ratio = 0;
};
Agreement agreement(const Eigen::Matrix3d& J, const Eigen::Matrix3d& reference) {
  Agreement a;
  for (int c = 0; c < 3; ++c) {
    const double n = J.col(c).norm(), r = reference.col(c).norm();
    const double cos = n > 0 && r > 0 ? J.col(c).dot(reference.col(c)) / (n * r) : -1.0;
    a.worst_angle = std::max(a.worst_angle, std::acos(std::clamp(cos, -1.0, 1.0)));
    a.min_ratio = std::min(a.min_ratio, r > 0 ? n / r : 0.0);
    a.max_ratio = std::max(a.max_ratio, r > 0 ? n / r : 0.0);
  }
  return a;
}
// The check: each actuator moves the twin's POM within 15 degrees of the direction the kinematic
// model says, by 0.5 to 1.1 times as far. About as far or less: the model holds the object
// rigidly at the pad centres with inextensible tendons, the twin's tendons stretch and its springs
// and contacts give (the 10% over: the twin's +-0.02 rad central differences against the model's
// derivative; the brush measured 1.01). On the eight grasps: 5 to 12 degrees, 0.55 to 1.01.
bool holds(const Agreement& a) { return a.worst_angle < 15 * M_PI / 180 && a.min_ratio >= 0.5 && a.max_ratio <= 1.1; }

// The twin at its grasp: its Jacobian (position rows, POM m per actuator rad, the camera's axes)
// and what the kinematic model needs to be evaluated there, the joint angles and the POM.
struct TwinGrasp {
  Eigen::Matrix3d J;
  std::vector<double> q;
  Eigen::Vector3d pom_C;
};
TwinGrasp at_the_twins_grasp(const HandModel& hand, const std::string& object_name) {
  const ObjectModel object = load_object_model(IJPF_SOURCE_DIR "/urdf/objects/" + object_name + ".urdf");
  HandWorld world(hand, WorldSettings{});
  GraspSettings grip;
  grip.holding_tension = 50;  // the shipped scenarios' grasp.holding_tension_n
  const GraspResult g = establish_grasp(world, object, default_placement(object), grip);
  EXPECT_TRUE(g.ok) << object_name << ": " << g.failure;
  TwinGrasp t;
  t.q.assign(hand.joints.size(), 0.0);
  for (const Tendon& tendon : hand.tendons)
    for (const Pulley& p : tendon.pulleys) t.q[p.joint] = world.joint_angle(p.joint);
  t.pom_C = (palm_camera_pose(world).inverse() * world.pom_pose()).translation();
  // The twin measures in the palm frame; the camera's axes are the palm's (model_o.urdf).
  t.J = measure_twin_jacobian(world, g.servo_goals, 0.02, 0.15).J.topRows(3);
  return t;
}
// The kinematic model of `hand` (the prior's sampler) at the twin's joint angles and POM.
Eigen::Matrix3d model_at(const HandModel& hand, const TwinGrasp& t) {
  Eigen::MatrixXd J;
  EXPECT_TRUE(kinematic_jacobian(hand, t.q, t.pom_C, &J));
  return J.topRows(3);
}

// The prior's own numbers against the twin's J^+: every entry within +-2 std, and the mean
// pointing the way J^+ does (cosine of the two as vectors of 9, at least 0.5). The first alone
// passed J^+ = 0 (the stds are 37 to 89 rad/m, the means at most 24); with the second, zero, a
// J^+ of servos winding the other way, and a prior made as if they did, fail. The prior is
// mirror-symmetric (its right and left rows agree), so it cannot tell those two fingers apart:
// that is the model check's job.
bool prior_holds(const filter::Prior& prior, const Eigen::Matrix3d& jinv) {
  const Eigen::ArrayXXd z = (jinv - prior.mean).array() / prior.std.array();
  const double n = jinv.norm() * prior.mean.norm();
  const double cosine = n > 0 ? (jinv.array() * prior.mean.array()).sum() / n : 0.0;
  return (z.abs() <= 2).all() && cosine >= 0.5;
}

// The prior (section III-C) is the kinematic model's inverse Jacobians over every grasp it can
// make; here the model is checked where the twin's eight grasps are, column by column, and the
// committed prior against the twin's J^+ (the committed prior is that model's:
// TheCommittedPriorIsCurrent). Both checks can fail, and do: for a wrong J^+ (zero; the twin's
// with the right and left fingers swapped; the twin's with its servos winding the other way) and
// for a wrong prior (one made from a hand description with spools of twice the radius; the prior
// of servos winding the other way). The old check (90% of J^+ entries within +-2 std of the
// prior) passed J^+ = 0 too.
TEST(KinematicPrior, TheModelBehindThePriorMovesThePomAsTheTwinDoes) {
  const HandModel hand = load_hand_model(kUrdf);
  const filter::Prior prior = filter::load_prior(IJPF_SOURCE_DIR "/data/model_o_prior.json");
  HandModel big_spools = hand;  // a wrong description: every spool twice its radius
  for (Tendon& t : big_spools.tendons) t.spool_radius *= 2;
  filter::Prior reversed = prior;  // the prior of servos winding the other way
  reversed.mean = -prior.mean;
  ASSERT_EQ(hand.tendons[1].name, "right");
  Eigen::Matrix3d swap_columns = Eigen::Matrix3d::Identity();
  swap_columns.col(1).swap(swap_columns.col(2));
  for (const char* name : {"yellow_cylinder", "blue_oval", "red_hexagon", "white_cuboid",
                           "blue_prism", "yellow_pear", "brush", "green_cube"}) {
    SCOPED_TRACE(name);
    const TwinGrasp t = at_the_twins_grasp(hand, name);
    const Eigen::Matrix3d model = model_at(hand, t);
    const Agreement a = agreement(t.J, model);
    const Eigen::Matrix3d jinv = t.J.inverse();
    std::printf("%s: worst column angle %.1f deg, twin / model length %.2f to %.2f, cosine of J^+ and the prior mean %.2f\n",
                name, a.worst_angle * 180 / M_PI, a.min_ratio, a.max_ratio,
                (jinv.array() * prior.mean.array()).sum() / (jinv.norm() * prior.mean.norm()));
    EXPECT_TRUE(holds(a));
    EXPECT_TRUE(prior_holds(prior, jinv));
    // A wrong J^+ fails: zero (no move at all), the fingers swapped, the servos reversed.
    EXPECT_FALSE(holds(agreement(Eigen::Matrix3d::Zero(), model)));
    EXPECT_FALSE(holds(agreement(t.J * swap_columns, model)));
    EXPECT_FALSE(holds(agreement(-t.J, model)));
    EXPECT_FALSE(prior_holds(prior, Eigen::Matrix3d::Zero()));
    EXPECT_FALSE(prior_holds(prior, -jinv));
    // A wrong prior fails: the model of the hand with the wrong spools, the reversed prior.
    EXPECT_FALSE(holds(agreement(t.J, model_at(big_spools, t))));
    EXPECT_FALSE(prior_holds(reversed, jinv));
  }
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
