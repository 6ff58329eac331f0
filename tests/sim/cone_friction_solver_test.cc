// The twin's contact solver (sim/src/cone_friction_solver.h): Bullet's multibody sequential
// impulses with the friction cone projected by a square root instead of atan2, sin and cos.
// Expected values come from Coulomb friction and from Bullet's own stock solver.
#include <gtest/gtest.h>

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <btBulletDynamicsCommon.h>

#include <cmath>
#include <memory>

#include "cone_friction_solver.h"
#include "ijpf/filter/rng.h"
#include "ijpf/sim/grasp.h"

namespace ijpf::sim {
namespace {

// The projection onto the friction disc, from geometry: a pair (a, b) outside the disc of radius
// R goes to R (a, b) / |(a, b)|, the nearest point of the disc; inside it is left alone.
TEST(FrictionDisc, ProjectsOntoTheCircleAlongThePair) {
  double ba = -1, bb = -1;
  // Bullet passes the rows' lower limits, -mu N: the bounds come back as magnitudes.
  ASSERT_TRUE(friction_disc_bounds(3.0, -4.0, -2.5, -2.5, &ba, &bb));
  EXPECT_DOUBLE_EQ(ba, 1.5);  // 2.5 * 3 / 5
  EXPECT_DOUBLE_EQ(bb, 2.0);  // 2.5 * 4 / 5
  EXPECT_NEAR(std::hypot(ba, bb), 2.5, 1e-15);
  // On the circle counts as outside (Bullet's >=): the bounds are the pair itself.
  ASSERT_TRUE(friction_disc_bounds(0.6, 0.8, -1.0, -1.0, &ba, &bb));
  EXPECT_NEAR(ba, 0.6, 1e-15);
  EXPECT_NEAR(bb, 0.8, 1e-15);
  // Inside: no bound.
  EXPECT_FALSE(friction_disc_bounds(0.3, 0.4, -1.0, -1.0, &ba, &bb));
  // A contact that pushes nothing has a disc of radius 0: any tangential impulse goes to zero,
  // including none at all (where the direction is undefined).
  ASSERT_TRUE(friction_disc_bounds(1e-3, 2e-3, 0.0, 0.0, &ba, &bb));
  EXPECT_EQ(ba, 0.0);
  EXPECT_EQ(bb, 0.0);
  ASSERT_TRUE(friction_disc_bounds(0.0, 0.0, 0.0, 0.0, &ba, &bb));
  EXPECT_EQ(ba, 0.0);
  EXPECT_EQ(bb, 0.0);
  // The same projection as Bullet's trigonometric form, (|R sin t|, |R cos t|) with
  // t = atan2(a, b), to rounding, all round the circle.
  for (int k = 0; k < 360; ++k) {
    const double t = (k + 0.5) * M_PI / 180.0, a = 7.0 * std::sin(t), b = 7.0 * std::cos(t);
    ASSERT_TRUE(friction_disc_bounds(a, b, -2.0, -2.0, &ba, &bb));
    const double th = std::atan2(a, b);
    EXPECT_NEAR(ba, std::fabs(2.0 * std::sin(th)), 1e-15) << k;
    EXPECT_NEAR(bb, std::fabs(2.0 * std::cos(th)), 1e-15) << k;
  }
}

// A 20 mm cube of 0.1 kg resting on a fixed multibody slab (the twin's case: a rigid object on
// multibody links), pushed horizontally through its centre. Coulomb friction with mu = 0.5:
// under a push F below mu m g it stays; above, it slides with a = F / m - mu g along the push.
// At 45 degrees to the solver's two friction directions (the palm's x and y here) a cone and a
// box differ: a box would hold a push up to sqrt(2) mu m g, a cone only mu m g.
struct SlidingBlock {
  std::unique_ptr<btDefaultCollisionConfiguration> config = std::make_unique<btDefaultCollisionConfiguration>();
  std::unique_ptr<btCollisionDispatcher> dispatcher = std::make_unique<btCollisionDispatcher>(config.get());
  std::unique_ptr<btDbvtBroadphase> broadphase = std::make_unique<btDbvtBroadphase>();
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  btBoxShape slab_shape{btVector3(0.2, 0.2, 0.01)};
  btBoxShape cube_shape{btVector3(0.01, 0.01, 0.01)};
  std::unique_ptr<btMultiBody> slab;
  std::unique_ptr<btMultiBodyLinkCollider> slab_collider;
  std::unique_ptr<btDefaultMotionState> motion;
  std::unique_ptr<btRigidBody> cube;
  static constexpr double kMass = 0.1, kMu = 0.5, kG = 9.81, kDt = 1e-3;

  explicit SlidingBlock(std::unique_ptr<btMultiBodyConstraintSolver> s, bool cone = true) : solver(std::move(s)) {
    world = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher.get(), broadphase.get(), solver.get(), config.get());
    world->setGravity(btVector3(0, 0, -kG));
    btContactSolverInfo& info = world->getSolverInfo();
    info.m_numIterations = 30;
    info.m_solverMode |= SOLVER_USE_ARTICULATED_WARMSTARTING;
    if (!cone) info.m_solverMode |= SOLVER_DISABLE_IMPLICIT_CONE_FRICTION;
    // The slab: a fixed-base multibody without links, its top face at z = 0.
    slab = std::make_unique<btMultiBody>(0, 0.0, btVector3(0, 0, 0), /*fixedBase=*/true, /*canSleep=*/false);
    slab->setBasePos(btVector3(0, 0, -0.01));
    slab->finalizeMultiDof();
    slab_collider = std::make_unique<btMultiBodyLinkCollider>(slab.get(), -1);
    slab_collider->setCollisionShape(&slab_shape);
    slab_collider->setWorldTransform(btTransform(btQuaternion::getIdentity(), btVector3(0, 0, -0.01)));
    slab_collider->setFriction(1.0);
    world->addCollisionObject(slab_collider.get(), btBroadphaseProxy::StaticFilter,
                              btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
    slab->setBaseCollider(slab_collider.get());
    world->addMultiBody(slab.get());
    // The cube, resting on it (Bullet multiplies the two frictions: 1.0 x 0.5).
    btVector3 inertia;
    cube_shape.calculateLocalInertia(kMass, inertia);
    motion = std::make_unique<btDefaultMotionState>(btTransform(btQuaternion::getIdentity(), btVector3(0, 0, 0.01)));
    cube = std::make_unique<btRigidBody>(kMass, motion.get(), &cube_shape, inertia);
    cube->setFriction(kMu);
    cube->setActivationState(DISABLE_DEACTIVATION);
    world->addRigidBody(cube.get());
  }
  ~SlidingBlock() {
    world->removeRigidBody(cube.get());
    world->removeMultiBody(slab.get());
    world->removeCollisionObject(slab_collider.get());
  }
  // Settles for 0.2 s, then pushes with `force` (N, horizontal) for `seconds`; returns the cube's
  // velocity at the end.
  btVector3 push(const btVector3& force, double seconds) {
    for (int i = 0; i < 200; ++i) world->stepSimulation(kDt, 0, kDt);
    const int n = static_cast<int>(std::lround(seconds / kDt));
    for (int i = 0; i < n; ++i) {
      cube->applyCentralForce(force);
      world->stepSimulation(kDt, 0, kDt);
    }
    return cube->getLinearVelocity();
  }
};

btVector3 along(double force, double deg) {
  const double t = deg * M_PI / 180.0;
  return btVector3(force * std::cos(t), force * std::sin(t), 0);
}

TEST(ConeFrictionSolver, SlidesAndSticksAsCoulombFrictionSays) {
  const double limit = SlidingBlock::kMu * SlidingBlock::kMass * SlidingBlock::kG;  // N
  for (double deg : {0.0, 45.0, 120.0}) {
    {  // under the limit: it stays
      SlidingBlock b(std::make_unique<ConeFrictionSolver>());
      const btVector3 v = b.push(along(0.8 * limit, deg), 0.3);
      EXPECT_LT(v.length(), 1e-6) << deg << " deg";
    }
    {  // over it: a = F / m - mu g = 0.2 mu g along the push, v = a t after t = 0.3 s
      SlidingBlock b(std::make_unique<ConeFrictionSolver>());
      const btVector3 v = b.push(along(1.2 * limit, deg), 0.3);
      const double expected = 0.2 * SlidingBlock::kMu * SlidingBlock::kG * 0.3;  // 0.294 m/s
      EXPECT_NEAR(v.length(), expected, 0.005 * expected) << deg << " deg";
      EXPECT_NEAR(v.dot(along(1.0, deg)) / v.length(), 1.0, 1e-3) << deg << " deg";  // along the push
    }
  }
  // The control that shows the 45 degree case tells a cone from a box: with Bullet's cone turned
  // off, each friction direction is bounded by mu N alone, and the same push is held.
  SlidingBlock box(std::make_unique<ConeFrictionSolver>(), /*cone=*/false);
  EXPECT_LT(box.push(along(1.2 * limit, 45.0), 0.3).length(), 1e-6);
}

// With Bullet's trigonometric projection kept, the re-implemented iteration is Bullet's stock
// btMultiBodyConstraintSolver to the last bit: a grasp of every row's kind (object against three
// fingers' links, joint limits, torsional friction) and 100 random moves, poses compared exactly.
// With the square root (the twin's "si") the same run differs only in rounding, which the twin's
// chaotic contacts carry to a fraction of a millimetre over the moves (BENCHMARKS.md issue 15).
TEST(ConeFrictionSolver, WithBulletsProjectionItIsBulletsSolverBitForBit) {
  const HandModel model = load_hand_model(IJPF_SOURCE_DIR "/urdf/model_o.urdf");
  const ObjectModel object = load_object_model(IJPF_SOURCE_DIR "/urdf/objects/yellow_pear.urdf");
  auto run = [&](const char* solver) {
    WorldSettings s;
    s.solver = solver;
    HandWorld world(model, s);
    const GraspResult g = establish_grasp(world, object, default_placement(object));
    EXPECT_TRUE(g.ok) << solver << ": " << g.failure;
    filter::Rng rng(7);
    std::vector<Eigen::Isometry3d> poses;
    for (int k = 0; k < 100; ++k) {
      for (int t = 0; t < static_cast<int>(model.tendons.size()); ++t)
        world.set_servo_goal(t, g.servo_goals[t] + 0.04 * rng.uniform() - 0.02);
      world.step(120);
      poses.push_back(world.object_pose());
    }
    return poses;
  };
  const auto stock = run("bullet-si"), atan2 = run("si-atan2"), sqrt = run("si");
  ASSERT_EQ(stock.size(), atan2.size());
  double apart = 0;
  for (size_t k = 0; k < stock.size(); ++k) {
    ASSERT_TRUE(stock[k].matrix() == atan2[k].matrix()) << "move " << k << ": the iteration is not Bullet's";
    apart = std::max(apart, (stock[k].translation() - sqrt[k].translation()).norm());
  }
  EXPECT_GT(apart, 0.0);  // the projection's rounding does change the last bits...
  // ...and no more than the twin's own noise: 500 moves and back leave the objects 0.1 to 0.6 mm
  // from where they started (`ijpf bench twin`); here 0.11 mm over 100 moves.
  EXPECT_LT(apart, 1e-3);
}

}  // namespace
}  // namespace ijpf::sim
