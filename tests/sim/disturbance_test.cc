// The twin's disturbances for drift scenarios (issue 19): a push gives the object the momentum
// of its impulse, F t = m v; a tendon lengthened by d settles where the spool-drive equation puts
// it with d taken off the spool's excursion, T = k_t (r_s theta - d) / (1 + k_t sum r_i^2 / k_i).
// Expected values from the URDFs' parameters and Newton, not from the simulation.
#include <gtest/gtest.h>

#include <cmath>

#include "ijpf/sim/hand_model.h"
#include "ijpf/sim/hand_world.h"
#include "ijpf/sim/object_model.h"

namespace ijpf::sim {
namespace {

const std::string kUrdf = IJPF_SOURCE_DIR "/urdf/model_o.urdf";

WorldSettings no_gravity() {
  WorldSettings s;
  s.gravity_P = Eigen::Vector3d::Zero();
  return s;
}

TEST(Disturbance, APushGivesTheObjectItsImpulsesMomentum) {
  const HandModel model = load_hand_model(kUrdf);
  const ObjectModel object = load_object_model(IJPF_SOURCE_DIR "/urdf/objects/blue_prism.urdf");
  HandWorld world(model, no_gravity());
  Eigen::Isometry3d X_PO = Eigen::Isometry3d::Identity();
  X_PO.translation() = Eigen::Vector3d(0, 0, 0.5);  // half a metre above the palm: nothing touches it
  world.add_object(object, X_PO, false);
  const Eigen::Vector3d F(0.3, -0.2, 0.1);  // N
  const double duration = 0.05;             // s: 50 steps of 1 ms
  world.push_object(F, Eigen::Vector3d::Zero(), duration);
  world.step(50);
  const Eigen::Vector3d v = world.object_velocity();
  EXPECT_LT((v - F * duration / object.link.mass).norm(), 1e-6 * (F * duration / object.link.mass).norm()) << v.transpose();
  world.step(50);  // the push is over: the velocity stays
  EXPECT_LT((world.object_velocity() - v).norm(), 1e-9);
  EXPECT_THROW(world.push_object(Eigen::Vector3d(NAN, 0, 0), Eigen::Vector3d::Zero(), 0.1), std::invalid_argument);
}

TEST(Disturbance, ALengthenedTendonSettlesAtTheSpoolDriveEquationLessItsLength) {
  const HandModel model = load_hand_model(kUrdf);
  const Tendon& tendon = model.tendons[0];
  double compliance = 0.0;
  for (const Pulley& p : tendon.pulleys) compliance += p.moment_arm * p.moment_arm / p.spring_stiffness;
  auto settled = [&](double lengthen) {
    HandWorld world(model, no_gravity());
    world.set_servo_goal(0, 0.01);  // rad of spool (the servo takes 7 counts)
    world.step(2000);
    world.lengthen_tendon(0, lengthen);
    world.step(8000);
    const double T = tendon.stiffness * (tendon.spool_radius * world.servo_angle(0) - lengthen) /
                     (1 + tendon.stiffness * compliance);
    EXPECT_NEAR(world.tendon_tension(0), T, 0.01 * T) << "lengthened by " << lengthen;
    return world.tendon_tension(0);
  };
  const double t0 = settled(0.0), t1 = settled(20e-6);  // 20 um of the spool's 110 um excursion
  EXPECT_LT(t1, t0);
}

}  // namespace
}  // namespace ijpf::sim
