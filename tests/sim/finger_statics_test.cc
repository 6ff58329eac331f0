// Static physics of the twin (issue 3, acceptance 1): a finger in free air under a known tendon
// tension settles where torque balance puts it, r_i T = k_i (q_i - q_i0), and with no tension at
// the spring rest angles. Expected values come from the URDF's parameters, not the simulation.
#include <gtest/gtest.h>

#include <cmath>

#include "ijpf/sim/grasp.h"
#include "ijpf/sim/hand_model.h"
#include "ijpf/sim/hand_world.h"

namespace ijpf::sim {
namespace {

const std::string kUrdf = IJPF_SOURCE_DIR "/urdf/model_o.urdf";

// Free air without gravity: springs, tendon and servo are the only torques.
WorldSettings no_gravity() {
  WorldSettings s;
  s.gravity_P = Eigen::Vector3d::Zero();
  return s;
}

// Gravity off: in free air and without gravity, springs and the tendon are the only torques.
TEST(FingerStatics, SettlesAtTheTorqueBalanceOfEveryJoint) {
  const HandModel model = load_hand_model(kUrdf);
  for (std::size_t t = 0; t < model.tendons.size(); ++t) {
    SCOPED_TRACE(model.tendons[t].name);
    HandWorld world(model, no_gravity());
    const double tension = 0.5;  // N
    world.set_tendon_tension(static_cast<int>(t), tension);
    for (std::size_t o = 0; o < model.tendons.size(); ++o)
      if (o != t) world.set_tendon_tension(static_cast<int>(o), 0.0);
    world.step(20000);  // 20 s: the slowest mode (proximal spring, damping ratio about 0.25) has died out
    for (const Pulley& p : model.tendons[t].pulleys) {
      const double expected = p.rest_angle + p.moment_arm * tension / p.spring_stiffness;
      EXPECT_NEAR(world.joint_angle(p.joint), expected, 0.01 * std::abs(expected))
          << model.joints[p.joint].name;
      EXPECT_LT(std::abs(world.joint_velocity(p.joint)), 1e-4);
    }
    // The other fingers, without tension, stay at their rest angles.
    for (std::size_t o = 0; o < model.tendons.size(); ++o) {
      if (o == t) continue;
      for (const Pulley& p : model.tendons[o].pulleys) {
        EXPECT_NEAR(world.joint_angle(p.joint), p.rest_angle, 1e-9) << model.joints[p.joint].name;
      }
    }
  }
}

// No tension: each joint returns to its spring rest angle (set away from 0 here, so the finger
// has to move there from the straight pose it starts in).
TEST(FingerStatics, WithoutTensionJointsRestAtTheirSpringRestAngles) {
  HandModel model = load_hand_model(kUrdf);
  model.tendons[1].pulleys[0].rest_angle = 0.2;
  model.tendons[1].pulleys[1].rest_angle = 0.1;
  HandWorld world(model, no_gravity());
  world.step(20000);
  EXPECT_EQ(world.tendon_tension(1), 0.0);  // spool at 0, joints curled: the tendon is slack
  EXPECT_NEAR(world.joint_angle(model.tendons[1].pulleys[0].joint), 0.2, 0.002);
  EXPECT_NEAR(world.joint_angle(model.tendons[1].pulleys[1].joint), 0.1, 0.001);
}

// The spool drive: with the spool wound by theta, tension and angles solve together
// T = k_t (r_s theta - sum r_i q_i) and q_i = r_i T / k_i, so
// T = k_t r_s theta / (1 + k_t sum r_i^2 / k_i).
TEST(FingerStatics, SpoolDriveMatchesTheTendonEquation) {
  const HandModel model = load_hand_model(kUrdf);
  HandWorld world(model, no_gravity());
  const Tendon& tendon = model.tendons[0];
  const double theta = 0.01;  // rad of spool (a goal of 6.5 counts; the servo takes 7)
  world.set_servo_goal(0, theta);
  world.step(8000);
  EXPECT_DOUBLE_EQ(world.servo_angle(0), 7 * 2 * M_PI / 4096);
  double compliance = 0.0;
  for (const Pulley& p : tendon.pulleys) compliance += p.moment_arm * p.moment_arm / p.spring_stiffness;
  const double T = tendon.stiffness * tendon.spool_radius * world.servo_angle(0) /
                   (1 + tendon.stiffness * compliance);
  EXPECT_NEAR(world.tendon_tension(0), T, 0.01 * T);
  for (const Pulley& p : tendon.pulleys)
    EXPECT_NEAR(world.joint_angle(p.joint), p.moment_arm * T / p.spring_stiffness,
                0.01 * p.moment_arm * T / p.spring_stiffness);
}

// The servo moves at its profile velocity and takes goals in whole encoder counts.
TEST(Servo, MovesAtTheProfileVelocityToAQuantizedGoal) {
  const HandModel model = load_hand_model(kUrdf);
  WorldSettings s = no_gravity();
  s.servo.profile_velocity = 2.0;
  HandWorld world(model, s);
  const double count = 2 * M_PI / 4096;
  world.set_servo_goal(0, 0.3);
  world.step(100);  // 0.1 s at 2 rad/s
  EXPECT_NEAR(world.servo_angle(0), 0.2, 1e-12);
  world.step(100);
  EXPECT_NEAR(world.servo_angle(0), std::round(0.3 / count) * count, 1e-12);
  EXPECT_NEAR(world.servo_present(0) / count, std::round(0.3 / count), 1e-9);
  world.set_servo_goal(0, 0.3 + 0.4 * count);  // under half a count more: no move
  world.step(10);
  EXPECT_NEAR(world.servo_angle(0), std::round(0.3 / count) * count, 1e-12);
}

// With a goal far past what the torque limit allows, the spool stops where the load is the
// limit: tension = torque_limit / spool_radius, and the free finger sits at that tension's
// torque balance.
TEST(Servo, YieldsAtTheTorqueLimit) {
  const HandModel model = load_hand_model(kUrdf);
  WorldSettings s = no_gravity();
  s.servo.torque_limit = 0.01;  // N m: 0.95 N of tension
  HandWorld world(model, s);
  world.set_servo_goal(1, 5.0);
  world.step(20000);
  const Tendon& tendon = model.tendons[1];
  const double T = s.servo.torque_limit / tendon.spool_radius;
  EXPECT_NEAR(world.tendon_tension(1), T, 0.01 * T);
  for (const Pulley& p : tendon.pulleys)
    EXPECT_NEAR(world.joint_angle(p.joint), p.moment_arm * T / p.spring_stiffness,
                0.01 * p.moment_arm * T / p.spring_stiffness);
  EXPECT_LT(world.servo_angle(1), 1.0);  // far from the goal of 5 rad
}

// Forward kinematics of the Bullet multibody agree with the URDF's own chain.
TEST(FingerStatics, BulletLinkPosesMatchTheUrdfChain) {
  const HandModel model = load_hand_model(kUrdf);
  HandWorld world(model, no_gravity());
  world.set_tendon_tension(1, 0.3);
  world.set_tendon_tension(0, 0.0);
  world.set_tendon_tension(2, 0.0);
  world.step(500);
  std::vector<double> q(model.joints.size(), 0.0);
  for (int a : model.abduction_joints) q[a] = model.abduction_hold;
  for (const Tendon& t : model.tendons)
    for (const Pulley& p : t.pulleys) q[p.joint] = world.joint_angle(p.joint);
  for (std::size_t l = 0; l < model.links.size(); ++l) {
    const Eigen::Isometry3d a = world.link_pose(static_cast<int>(l));
    const Eigen::Isometry3d b = model.link_pose(static_cast<int>(l), q);
    EXPECT_LT((a.translation() - b.translation()).norm(), 1e-9) << model.links[l].name;
    EXPECT_LT((a.linear() - b.linear()).norm(), 1e-9) << model.links[l].name;
  }
}

// Statics in a grasp, from the solver's contact forces (HandWorld::object_contact_forces):
// each finger joint balances its tendon and spring torque r_i T - k_i (q_i - q_i0) against the
// moments of the links' weights and of the forces the object presses back with, and the object
// balances its weight against the contact forces. Expected values come from the URDF's tendon
// parameters, the link masses and gravity; the contact forces come out of Bullet's solver, so
// a sign, frame or friction-direction slip in either shows up here.
struct StaticsCase {
  const char* object;
  double gravity_z;
};

class GraspStatics : public ::testing::TestWithParam<StaticsCase> {};

TEST_P(GraspStatics, EveryJointAndTheObjectBalance) {
  const HandModel model = load_hand_model(kUrdf);
  const ObjectModel object =
      load_object_model(std::string(IJPF_SOURCE_DIR "/urdf/objects/") + GetParam().object + ".urdf");
  WorldSettings s;
  s.gravity_P = Eigen::Vector3d(0, 0, GetParam().gravity_z);
  HandWorld world(model, s);
  const GraspResult g = establish_grasp(world, object, default_placement(object));
  ASSERT_TRUE(g.ok) << g.failure;
  world.step(500);
  // The object never quite stops (the solver leaves it trembling at 0.1 to 0.5 mm/s, forces
  // +-5% of its weight from step to step), so the balances are of means over 0.5 s: what
  // momentum says must hold on average.
  const int steps = 500;
  Eigen::Vector3d total = Eigen::Vector3d::Zero();
  std::vector<double> drive(model.joints.size(), 0.0), load(model.joints.size(), 0.0);
  for (int k = 0; k < steps; ++k) {
    world.step();
    const std::vector<HandWorld::ContactForce> forces = world.object_contact_forces();
    for (const HandWorld::ContactForce& c : forces) {
      EXPECT_GT(c.normal_force, 0.0);
      total += c.force_P / steps;
    }
    for (const Tendon& t : model.tendons) {
      const double T = world.tendon_tension(static_cast<int>(&t - model.tendons.data()));
      for (std::size_t i = 0; i < t.pulleys.size(); ++i) {
        const Pulley& p = t.pulleys[i];
        const JointModel& j = model.joints[p.joint];
        const Eigen::Isometry3d X = world.link_pose(j.child_link);
        const Eigen::Vector3d o = X.translation(), axis = X.linear() * j.axis;
        drive[p.joint] += (p.moment_arm * T - p.spring_stiffness * (world.joint_angle(p.joint) - p.rest_angle)) / steps;
        // Moments about the joint of everything the links beyond it carry.
        for (std::size_t k2 = i; k2 < t.pulleys.size(); ++k2) {
          const int l = model.joints[t.pulleys[k2].joint].child_link;
          const Eigen::Vector3d com = world.link_pose(l) * model.links[l].X_LI.translation();
          load[p.joint] += (com - o).cross(model.links[l].mass * s.gravity_P).dot(axis) / steps;
          for (const HandWorld::ContactForce& c : forces)
            if (c.link == l) load[p.joint] += (c.point_P - o).cross(-c.force_P).dot(axis) / steps;
        }
      }
    }
  }
  const Eigen::Vector3d weight = object.link.mass * s.gravity_P;
  EXPECT_LT((total + weight).norm(), 0.02 * weight.norm()) << "contacts " << total.transpose();
  for (const Tendon& t : model.tendons)
    for (const Pulley& p : t.pulleys) {
      const std::string& name = model.joints[p.joint].name;
      EXPECT_GT(drive[p.joint], 0.0) << name;
      EXPECT_NEAR(drive[p.joint] + load[p.joint], 0.0, 0.02 * drive[p.joint]) << name << ": drive " << drive[p.joint] << " N m";
    }
}

INSTANTIATE_TEST_SUITE_P(Objects, GraspStatics,
                         ::testing::Values(StaticsCase{"blue_prism", -9.81},
                                           StaticsCase{"yellow_cylinder", 9.81},
                                           StaticsCase{"yellow_pear", -9.81}),
                         [](const ::testing::TestParamInfo<StaticsCase>& i) {
                           return std::string(i.param.object) + (i.param.gravity_z < 0 ? "_palm_up" : "_turned_over");
                         });


// A servo's zero offset of k counts (the horn mounted k counts round from nominal) is the same
// hand with that tendon's slack angle k counts later in the encoder's frame: a goal of n counts
// puts the spool k counts short of n, so joints and tension settle as in a hand without offset
// whose tendon goes taut k counts later. The encoder then reads the goal, in both.
TEST(FingerStatics, AServoZeroOffsetIsASlackAngleShift) {
  const HandModel model = load_hand_model(kUrdf);
  const int t = 1;
  const double k = 1.5;  // counts
  WorldSettings with_offset = no_gravity();
  with_offset.servo.zero_offset_counts = {0.0, k, 0.0};
  HandModel shifted = model;
  const double count = 2 * M_PI / with_offset.servo.counts_per_rev;
  shifted.tendons[t].slack_angle += k * count;
  HandWorld a(model, with_offset), b(shifted, no_gravity());
  const double goal = std::round((model.tendons[t].slack_angle + 0.4) / count) * count;  // taut
  for (HandWorld* w : {&a, &b}) {
    w->set_servo_goal(t, goal);
    w->step(20000);  // 20 s: settled (FingerStatics.SettlesAtTheTorqueBalanceOfEveryJoint)
  }
  EXPECT_GT(a.tendon_tension(t), 0.5);  // taut
  EXPECT_NEAR(a.tendon_tension(t), b.tendon_tension(t), 1e-6);
  for (const Pulley& p : model.tendons[t].pulleys) EXPECT_NEAR(a.joint_angle(p.joint), b.joint_angle(p.joint), 1e-9);
  EXPECT_NEAR(a.servo_present(t), goal, 1e-12);
  EXPECT_NEAR(b.servo_present(t), goal, 1e-12);
  EXPECT_NEAR(a.servo_angle(t), goal, 1e-12);
  EXPECT_THROW(HandWorld(model, [] { WorldSettings s; s.servo.zero_offset_counts = {1.0}; return s; }()),
               std::invalid_argument);
}

// The contact solver is named, not guessed: only the twin's sequential impulses ("si"), Bullet's
// stock ones ("bullet-si", and "si-atan2" that reproduces them) and Bullet's MLCP solver ("mlcp"),
// kept for comparison, are known.
TEST(FingerStatics, AnUnknownContactSolverIsRefused) {
  const HandModel model = load_hand_model(kUrdf);
  for (const char* name : {"", "SI", "pgs"}) {
    WorldSettings s;
    s.solver = name;
    EXPECT_THROW(HandWorld(model, s), std::invalid_argument) << name;
  }
  for (const char* name : {"si", "si-atan2", "bullet-si", "mlcp"}) {
    WorldSettings s;
    s.solver = name;
    EXPECT_NO_THROW(HandWorld(model, s)) << name;
  }
}

}  // namespace
}  // namespace ijpf::sim
