#include "ijpf/sim/hand_world.h"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>
#include <BulletDynamics/Featherstone/btMultiBodyMLCPConstraintSolver.h>
#include <BulletDynamics/MLCPSolvers/btDantzigSolver.h>
#include <btBulletDynamicsCommon.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "cone_friction_solver.h"
#include "convex_union_shape.h"
#include "ijpf/hal/profile.h"

#ifndef BT_USE_DOUBLE_PRECISION
#ifndef IJPF_BULLET_SINGLE
#error "ijpf needs the float64 build of Bullet (IJPF_BULLET_SINGLE builds on float32 for a comparison)"
#endif
#else
static_assert(sizeof(btScalar) == sizeof(double), "ijpf needs the float64 build of Bullet");
#endif

namespace ijpf::sim {
namespace {

btVector3 bt(const Eigen::Vector3d& v) { return btVector3(v.x(), v.y(), v.z()); }
btQuaternion bt_rotation(const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  return btQuaternion(q.x(), q.y(), q.z(), q.w());
}
btTransform bt_pose(const Eigen::Isometry3d& X) {
  return btTransform(bt_rotation(X.linear()), bt(Eigen::Vector3d(X.translation())));
}
Eigen::Isometry3d eig(const btTransform& t) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const btQuaternion q = t.getRotation();
  X.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(t.getOrigin().x(), t.getOrigin().y(), t.getOrigin().z());
  return X;
}

// Collision groups: the hand's links touch objects, not each other or the palm.
constexpr int kHandGroup = 1;
constexpr int kObjectGroup = 2;

// Bullet wants a diagonal inertia in the body frame: the link's principal inertial frame (in the
// link frame) and its principal moments.
Eigen::Isometry3d principal_frame(const LinkModel& link, Eigen::Vector3d* moments) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig3(link.inertia);
  Eigen::Matrix3d V = eig3.eigenvectors();
  if (V.determinant() < 0) V.col(2) = -V.col(2);
  *moments = eig3.eigenvalues();
  Eigen::Isometry3d X = link.X_LI;
  X.linear() = link.X_LI.linear() * V;
  return X;
}

// A compound of the link's shapes in its Bullet frame X_LB; the shapes go to `children`
// (Bullet's compound does not own them). Margins of 1 mm for centimetre objects and
// sub-millimetre motion (twin-notes.md). The shapes of one <ijpf:convex_union> are one child, a
// ConvexUnionShape at their mean position.
std::unique_ptr<btCompoundShape> make_compound(
    const std::vector<CollisionShape>& shapes, const Eigen::Isometry3d& X_LB,
    std::vector<std::unique_ptr<btCollisionShape>>* children) {
  constexpr double kMargin = 0.001;
  auto compound = std::make_unique<btCompoundShape>();
  std::vector<std::vector<ConvexUnionShape::Child>> unions;
  for (const CollisionShape& cs : shapes) {
    std::unique_ptr<btConvexShape> shape;
    switch (cs.kind) {
      case CollisionShape::Kind::kBox:
        shape = std::make_unique<btBoxShape>(bt(Eigen::Vector3d(cs.size / 2)));
        break;
      case CollisionShape::Kind::kCylinder:
        shape = std::make_unique<btCylinderShapeZ>(btVector3(cs.size.x(), cs.size.y(), cs.size.z() / 2));
        break;
      case CollisionShape::Kind::kSphere: shape = std::make_unique<btSphereShape>(cs.size.x()); break;
    }
    shape->setMargin(kMargin);
    const btTransform pose = bt_pose(X_LB.inverse() * cs.X_LS);
    if (cs.convex_union >= 0) {
      if (static_cast<int>(unions.size()) <= cs.convex_union) unions.resize(cs.convex_union + 1);
      unions[cs.convex_union].push_back({shape.get(), pose});
    } else {
      compound->addChildShape(pose, shape.get());
    }
    children->push_back(std::move(shape));
  }
  for (std::vector<ConvexUnionShape::Child>& parts : unions) {
    if (parts.empty()) continue;
    btVector3 centre(0, 0, 0);
    for (const auto& c : parts) centre += c.pose.getOrigin();
    const btTransform X_BU(btMatrix3x3::getIdentity(), centre / btScalar(parts.size()));
    for (auto& c : parts) c.pose = X_BU.inverse() * c.pose;
    auto shape = std::make_unique<ConvexUnionShape>(std::move(parts), kMargin);
    compound->addChildShape(X_BU, shape.get());
    children->push_back(std::move(shape));
  }
  return compound;
}

}  // namespace

struct HandWorld::Impl {
  // Bullet objects, destroyed in reverse order of creation.
  std::unique_ptr<btDefaultCollisionConfiguration> config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btDantzigSolver> dantzig;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  // The hand as fixed-base multibodies: the root's, and one for each subtree fixed to the root
  // (a finger whose first link is bolted to the palm or held at its abduction). A fixed base
  // moves nothing, so the subtrees' dynamics are their own either way; apart, each contact row
  // spans only its finger's joints, not the whole hand's.
  std::vector<std::unique_ptr<btMultiBody>> bodies;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits;

  std::vector<int> link_body;            // model link -> its multibody in `bodies` (-1: none)
  std::vector<int> bullet_link;          // model link -> link of that multibody (-1 base, -2 none)
  std::vector<int> joint_link;           // model joint -> multibody link of its child (-1: none)
  std::vector<int> joint_body;           // model joint -> the multibody of its child (-1: none)
  std::vector<Eigen::Isometry3d> X_LB;   // model link -> Bullet (principal inertial) frame
  std::vector<double> spool, goal, forced, tension;
  std::vector<double> slack_shift;  // rad added to each tendon's slack angle (lengthen_tendon)
  ServoSettings servo;
  // A push on the object (push_object) until push_until s.
  btVector3 push_force{0, 0, 0}, push_torque{0, 0, 0};
  double push_until = -1;
  double object_friction = 0, object_spinning_friction = 0;  // as added
  double dt = 1e-3, t = 0.0;

  double count() const { return 2.0 * M_PI / servo.counts_per_rev; }
  double zero_offset(int t) const { return servo.zero_offset_counts.empty() ? 0.0 : servo.zero_offset_counts[t]; }

  // The model link on the other side of a contact manifold with the object, or -1 (not the
  // object's, or not a hand link). `sign` is +1 when the object is the manifold's body 0 (the
  // one the solver pushes along the normal), -1 when it is body 1.
  int object_manifold_link(const btPersistentManifold* pm, double* sign) const {
    const btCollisionObject* other = nullptr;
    if (pm->getBody0() == object_body.get()) other = pm->getBody1(), *sign = 1.0;
    else if (pm->getBody1() == object_body.get()) other = pm->getBody0(), *sign = -1.0;
    const auto* col = other ? btMultiBodyLinkCollider::upcast(other) : nullptr;
    if (col == nullptr) return -1;
    for (std::size_t l = 0; l < bullet_link.size(); ++l)
      if (link_body[l] >= 0 && bodies[link_body[l]].get() == col->m_multiBody && bullet_link[l] == col->m_link)
        return static_cast<int>(l);
    return -1;
  }
  btMultiBody& joint_multibody(int joint) const { return *bodies[joint_body[joint]]; }

  // The object.
  const ObjectModel* object = nullptr;
  Eigen::Isometry3d object_X_OB = Eigen::Isometry3d::Identity();  // object's Bullet frame
  std::unique_ptr<btCollisionShape> object_shape;
  std::vector<std::unique_ptr<btCollisionShape>> object_children;
  std::unique_ptr<btDefaultMotionState> object_motion;
  std::unique_ptr<btRigidBody> object_body;
  std::unique_ptr<btGeneric6DofSpring2Constraint> object_hold;

  ~Impl() {
    if (world) {
      if (object_hold) world->removeConstraint(object_hold.get());
      if (object_body) world->removeRigidBody(object_body.get());
      for (auto& l : limits) world->removeMultiBodyConstraint(l.get());
      for (auto& c : colliders) world->removeCollisionObject(c.get());
      for (auto& b : bodies) world->removeMultiBody(b.get());
    }
  }
};

HandWorld::HandWorld(const HandModel& model, const WorldSettings& s)
    : model_(model), impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (!(s.time_step > 0.0)) throw std::invalid_argument("time_step must be > 0");
  m.dt = s.time_step;
  m.servo = s.servo;
  if (!(s.servo.counts_per_rev > 0) || !(s.servo.profile_velocity > 0) ||
      !(s.servo.torque_limit > 0))
    throw std::invalid_argument("servo counts_per_rev, profile_velocity and torque_limit must be > 0");
  if (!s.servo.zero_offset_counts.empty() && s.servo.zero_offset_counts.size() != model.tendons.size())
    throw std::invalid_argument("servo zero_offset_counts: one per tendon (" + std::to_string(model.tendons.size()) +
                                "), got " + std::to_string(s.servo.zero_offset_counts.size()));
  for (double o : s.servo.zero_offset_counts)
    if (!std::isfinite(o)) throw std::invalid_argument("servo zero_offset_counts must be finite");
  m.config = std::make_unique<btDefaultCollisionConfiguration>();
  m.dispatcher = std::make_unique<btCollisionDispatcher>(m.config.get());
  m.broadphase = std::make_unique<btDbvtBroadphase>();
  if (s.solver == "mlcp") {
    m.dantzig = std::make_unique<btDantzigSolver>();
    m.solver = std::make_unique<btMultiBodyMLCPConstraintSolver>(m.dantzig.get());
  } else if (s.solver == "si") {
    m.solver = std::make_unique<ConeFrictionSolver>();
  } else if (s.solver == "si-atan2") {
    m.solver = std::make_unique<ConeFrictionSolver>(/*use_atan2=*/true);
  } else if (s.solver == "bullet-si") {
    m.solver = std::make_unique<btMultiBodyConstraintSolver>();
  } else {
    throw std::invalid_argument("solver must be si, si-atan2, bullet-si or mlcp, got " + s.solver);
  }
  m.world = std::make_unique<btMultiBodyDynamicsWorld>(m.dispatcher.get(), m.broadphase.get(),
                                                       m.solver.get(), m.config.get());
  m.world->setGravity(bt(s.gravity_P));
  // Contact settings for centimetre objects and sub-millimetre motion (twin-notes.md: these
  // behaved in a first grasp experiment): soft position correction, tight slop.
  btContactSolverInfo& info = m.world->getSolverInfo();
  if (s.solver_iterations < 1) throw std::invalid_argument("solver_iterations must be >= 1");
  info.m_numIterations = s.solver_iterations;
  if (s.articulated_warmstarting) info.m_solverMode |= SOLVER_USE_ARTICULATED_WARMSTARTING;
  if (!(s.residual_threshold >= 0.0) || !std::isfinite(s.residual_threshold))
    throw std::invalid_argument("residual_threshold must be a finite number >= 0");
  info.m_leastSquaresResidualThreshold = s.residual_threshold;
  info.m_erp2 = 0.08;
  info.m_frictionERP = 0.2;
  info.m_linearSlop = 1e-5;
  gContactBreakingThreshold = 0.002;

  const int nl = static_cast<int>(model.links.size());
  m.bullet_link.assign(nl, -2);
  m.joint_link.assign(model.joints.size(), -1);
  m.joint_body.assign(model.joints.size(), -1);
  m.X_LB.assign(nl, Eigen::Isometry3d::Identity());
  // Principal axes of each link's inertia: Bullet wants a diagonal inertia in the link frame.
  std::vector<Eigen::Vector3d> principal(nl, Eigen::Vector3d::Zero());
  for (int l = 0; l < nl; ++l)
    if (model.links[l].mass > 0.0) m.X_LB[l] = principal_frame(model.links[l], &principal[l]);
  // Multibody links: every model link with mass except the root; frame-only links (no mass,
  // like the camera) must be leaves and stay out of the dynamics. A link with mass fixed to the
  // root (by a fixed joint or a held abduction) is the base of a multibody of its own.
  if (model.links[0].mass <= 0.0)
    throw std::invalid_argument(model.source + ": root link '" + model.links[0].name + "' needs a mass");
  auto held_joint = [&](int joint) {
    for (int a : model.abduction_joints)
      if (a == joint) return true;
    return false;
  };
  m.link_body.assign(nl, -1);
  std::vector<int> base_of_body{0}, links_of_body{0};
  m.link_body[0] = 0;
  m.bullet_link[0] = -1;
  for (int l = 1; l < nl; ++l) {
    const LinkModel& link = model.links[l];
    if (!(link.mass > 0.0)) {
      if (!link.shapes.empty())
        throw std::invalid_argument(model.source + ": link '" + link.name + "' has collision shapes but no mass");
      continue;
    }
    const JointModel& j = model.joints[link.parent_joint];
    if (m.link_body[j.parent_link] < 0)
      throw std::invalid_argument(model.source + ": link '" + link.name + "' hangs from a massless link");
    if (j.parent_link == 0 && (j.kind != JointModel::Kind::kRevolute || held_joint(link.parent_joint))) {
      m.link_body[l] = static_cast<int>(base_of_body.size());
      m.bullet_link[l] = -1;
      base_of_body.push_back(l);
      links_of_body.push_back(0);
    } else {
      m.link_body[l] = m.link_body[j.parent_link];
      m.bullet_link[l] = links_of_body[m.link_body[l]]++;
    }
  }
  // Each link's frame in its parent's at q = 0, a held abduction turned to its hold angle; and in
  // the root's (the world's origin), for the bases' poses.
  std::vector<Eigen::Isometry3d> X_PL(nl, Eigen::Isometry3d::Identity()), X_WL(nl, Eigen::Isometry3d::Identity());
  for (int l = 1; l < nl; ++l) {
    const JointModel& j = model.joints[model.links[l].parent_joint];
    X_PL[l] = j.X_PJ;
    if (held_joint(model.links[l].parent_joint)) X_PL[l] = j.X_PJ * Eigen::AngleAxisd(model.abduction_hold, j.axis);
    X_WL[l] = X_WL[j.parent_link] * X_PL[l];
  }
  for (std::size_t b = 0; b < base_of_body.size(); ++b) {
    const int base = base_of_body[b];
    auto body = std::make_unique<btMultiBody>(links_of_body[b], model.links[base].mass, bt(principal[base]), true, false);
    body->setBaseWorldTransform(bt_pose(X_WL[base] * m.X_LB[base]));
    body->setLinearDamping(0.0);  // joint damping comes from the tendon model only
    body->setAngularDamping(0.0);
    body->setHasSelfCollision(false);
    m.bodies.push_back(std::move(body));
  }

  for (int l = 1; l < nl; ++l) {
    const int bl = m.bullet_link[l];
    if (bl < 0) continue;
    const LinkModel& link = model.links[l];
    const JointModel& j = model.joints[link.parent_joint];
    btMultiBody& body = *m.bodies[m.link_body[l]];
    const int parent_bl = m.bullet_link[j.parent_link];
    const Eigen::Isometry3d& X_PB = m.X_LB[j.parent_link];  // parent's Bullet frame in parent link frame
    const Eigen::Isometry3d& X_CB = m.X_LB[l];              // child's Bullet frame in child link frame
    const bool held = held_joint(link.parent_joint);
    const Eigen::Isometry3d& X_PJ = X_PL[l];
    // Rotation parent Bullet frame -> child Bullet frame at q = 0, and Bullet's offsets.
    const Eigen::Matrix3d R_BP_BC = X_PB.linear().transpose() * X_PJ.linear() * X_CB.linear();
    const btQuaternion rot_parent_to_this = bt_rotation(R_BP_BC.transpose());
    const Eigen::Vector3d parent_com_to_pivot =
        X_PB.linear().transpose() * (X_PJ.translation() - X_PB.translation());
    const Eigen::Vector3d pivot_to_com = X_CB.linear().transpose() * X_CB.translation();
    if (j.kind == JointModel::Kind::kRevolute && !held) {
      const Eigen::Vector3d axis = X_CB.linear().transpose() * j.axis;
      body.setupRevolute(bl, link.mass, bt(principal[l]), parent_bl, rot_parent_to_this,
                         bt(axis), bt(parent_com_to_pivot), bt(pivot_to_com), true);
      m.joint_link[link.parent_joint] = bl;
      m.joint_body[link.parent_joint] = m.link_body[l];
    } else {
      body.setupFixed(bl, link.mass, bt(principal[l]), parent_bl, rot_parent_to_this,
                      bt(parent_com_to_pivot), bt(pivot_to_com), true);
    }
  }
  for (auto& body : m.bodies) {
    body->finalizeMultiDof();
    m.world->addMultiBody(body.get());
  }

  // Collision shapes, in each link's Bullet frame.
  for (int l = 0; l < nl; ++l) {
    const LinkModel& link = model.links[l];
    if (link.shapes.empty() || m.bullet_link[l] == -2) continue;
    auto compound = make_compound(link.shapes, m.X_LB[l], &m.shapes);
    btMultiBody& body = *m.bodies[m.link_body[l]];
    auto col = std::make_unique<btMultiBodyLinkCollider>(&body, m.bullet_link[l]);
    col->setCollisionShape(compound.get());
    col->setFriction(1.0);  // combined with the object's coefficient (product)
    col->setCollisionFlags(col->getCollisionFlags() | btCollisionObject::CF_HAS_FRICTION_ANCHOR);
    m.shapes.push_back(std::move(compound));
    m.world->addCollisionObject(col.get(), kHandGroup, kObjectGroup);
    if (m.bullet_link[l] == -1) body.setBaseCollider(col.get());
    else body.getLink(m.bullet_link[l]).m_collider = col.get();
    m.colliders.push_back(std::move(col));
  }
  // Joint limits as limit constraints.
  for (std::size_t j = 0; j < model.joints.size(); ++j) {
    if (m.joint_link[j] < 0) continue;
    auto lim = std::make_unique<btMultiBodyJointLimitConstraint>(
        &m.joint_multibody(static_cast<int>(j)), m.joint_link[j], model.joints[j].lower, model.joints[j].upper);
    m.world->addMultiBodyConstraint(lim.get());
    m.limits.push_back(std::move(lim));
  }
  for (const Tendon& t : model.tendons)
    for (const Pulley& p : t.pulleys)
      if (m.joint_link[p.joint] < 0)
        throw std::invalid_argument(model.source + ": tendon '" + t.name + "' pulls joint '" +
                                    model.joints[p.joint].name + "', which is held fixed");
  m.spool.assign(model.tendons.size(), 0.0);
  m.goal.assign(model.tendons.size(), 0.0);
  m.forced.assign(model.tendons.size(), std::numeric_limits<double>::quiet_NaN());
  m.tension.assign(model.tendons.size(), 0.0);
  m.slack_shift.assign(model.tendons.size(), 0.0);
  btAlignedObjectArray<btQuaternion> scratch_q;
  btAlignedObjectArray<btVector3> scratch_m;
  for (auto& body : m.bodies) {
    body->forwardKinematics(scratch_q, scratch_m);
    body->updateCollisionObjectWorldTransforms(scratch_q, scratch_m);
  }
}

HandWorld::~HandWorld() = default;

void HandWorld::set_servo_goal(int tendon, double goal) {
  // The servo takes goals in whole encoder counts; the spool turns to where the encoder reads that.
  impl_->goal.at(tendon) = (std::round(goal / impl_->count()) - impl_->zero_offset(tendon)) * impl_->count();
}
double HandWorld::servo_angle(int tendon) const {
  return impl_->spool.at(tendon) + impl_->zero_offset(tendon) * impl_->count();
}
double HandWorld::servo_present(int tendon) const {
  return std::round(impl_->spool.at(tendon) / impl_->count() + impl_->zero_offset(tendon)) * impl_->count();
}
void HandWorld::set_tendon_tension(int tendon, double tension) {
  impl_->forced.at(tendon) = tension;
}

void HandWorld::step(int steps) {
  const hal::profile::Scope timed(hal::profile::Part::kPhysics);
  Impl& m = *impl_;
  for (int s = 0; s < steps; ++s) {
    // Tendon and spring torques; Bullet clears joint torques after each internal step, so they
    // are applied before every one (one internal step per call).
    for (std::size_t t = 0; t < model_.tendons.size(); ++t) {
      const Tendon& tendon = model_.tendons[t];
      double T = m.forced[t];
      if (std::isnan(T)) {
        // The servo: toward the goal at most at the profile velocity, but not past the angle
        // where the tendon's load reaches the torque limit.
        double joints = 0.0;
        for (const Pulley& p : tendon.pulleys)
          joints += p.moment_arm * m.joint_multibody(p.joint).getJointPos(m.joint_link[p.joint]);
        const double step = m.servo.profile_velocity * m.dt;
        double theta = m.spool[t] + std::clamp(m.goal[t] - m.spool[t], -step, step);
        const double slack_angle = tendon.slack_angle + m.slack_shift[t];
        const double theta_limit =
            slack_angle +
            (m.servo.torque_limit / (tendon.spool_radius * tendon.stiffness) + joints) /
                tendon.spool_radius;
        theta = std::min(theta, theta_limit);
        m.spool[t] = theta;
        const double excursion = tendon.spool_radius * (theta - slack_angle) - joints;
        T = tendon.stiffness * std::max(0.0, excursion);  // a slack tendon pushes nothing
      }
      m.tension[t] = T;
      for (const Pulley& p : tendon.pulleys) {
        const int bl = m.joint_link[p.joint];
        btMultiBody& body = m.joint_multibody(p.joint);
        const double q = body.getJointPos(bl), dq = body.getJointVel(bl);
        body.addJointTorque(bl, p.moment_arm * T - p.spring_stiffness * (q - p.rest_angle) -
                                       p.damping * dq);
      }
    }
    // Bullet clears a rigid body's forces after each internal step too.
    if (m.object_body && m.t < m.push_until) {
      m.object_body->applyCentralForce(m.push_force);
      m.object_body->applyTorque(m.push_torque);
    }
    m.world->stepSimulation(m.dt, 0, m.dt);
    m.t += m.dt;
  }
}

double HandWorld::time() const { return impl_->t; }
double HandWorld::time_step() const { return impl_->dt; }

double HandWorld::joint_angle(int joint) const {
  const int bl = impl_->joint_link.at(joint);
  if (bl < 0) throw std::out_of_range("joint " + model_.joints.at(joint).name + " is not simulated");
  return impl_->joint_multibody(joint).getJointPos(bl);
}
double HandWorld::joint_velocity(int joint) const {
  const int bl = impl_->joint_link.at(joint);
  if (bl < 0) throw std::out_of_range("joint " + model_.joints.at(joint).name + " is not simulated");
  return impl_->joint_multibody(joint).getJointVel(bl);
}
double HandWorld::tendon_tension(int tendon) const { return impl_->tension.at(tendon); }

Eigen::Isometry3d HandWorld::link_pose(int link) const {
  const Impl& m = *impl_;
  const int bl = m.bullet_link.at(link);
  if (bl == -2) {
    // A frame-only link: its parent's pose times the fixed joint.
    const JointModel& j = model_.joints[model_.links[link].parent_joint];
    return link_pose(j.parent_link) * j.X_PJ;
  }
  const btMultiBody& body = *m.bodies[m.link_body[link]];
  btTransform X_WB = body.getBaseWorldTransform();
  if (bl >= 0) {
    X_WB.setOrigin(body.localPosToWorld(bl, btVector3(0, 0, 0)));
    X_WB.setBasis(body.localFrameToWorld(bl, btMatrix3x3::getIdentity()));
  }
  return eig(X_WB) * m.X_LB[link].inverse();
}

void HandWorld::add_object(const ObjectModel& object, const Eigen::Isometry3d& X_PO,
                           bool held_in_place) {
  Impl& m = *impl_;
  if (m.object_body) throw std::logic_error("add_object: the world holds an object already");
  m.object = &object;
  Eigen::Vector3d moments;
  m.object_X_OB = principal_frame(object.link, &moments);
  auto compound = make_compound(object.link.shapes, m.object_X_OB, &m.object_children);
  m.object_motion = std::make_unique<btDefaultMotionState>(bt_pose(X_PO * m.object_X_OB));
  btRigidBody::btRigidBodyConstructionInfo ci(object.link.mass, m.object_motion.get(),
                                              compound.get(), bt(moments));
  ci.m_friction = object.friction;
  ci.m_spinningFriction = object.spinning_friction;
  m.object_friction = object.friction;
  m.object_spinning_friction = object.spinning_friction;
  ci.m_rollingFriction = 0.0;
  ci.m_linearDamping = 0.0;
  ci.m_angularDamping = 0.0;
  m.object_shape = std::move(compound);
  m.object_body = std::make_unique<btRigidBody>(ci);
  m.object_body->setActivationState(DISABLE_DEACTIVATION);
  m.object_body->setCollisionFlags(m.object_body->getCollisionFlags() |
                                   btCollisionObject::CF_HAS_FRICTION_ANCHOR);
  m.world->addRigidBody(m.object_body.get(), kObjectGroup, kHandGroup | kObjectGroup);
  if (held_in_place) {
    m.object_hold = std::make_unique<btGeneric6DofSpring2Constraint>(
        *m.object_body, btTransform::getIdentity());
    for (int i = 0; i < 6; ++i) m.object_hold->setLimit(i, 0.0, 0.0);
    m.world->addConstraint(m.object_hold.get());
  }
}

void HandWorld::release_object() {
  Impl& m = *impl_;
  if (m.object_hold) {
    m.world->removeConstraint(m.object_hold.get());
    m.object_hold.reset();
  }
}

bool HandWorld::has_object() const { return impl_->object_body != nullptr; }

const ObjectModel& HandWorld::object() const {
  if (!impl_->object) throw std::logic_error("object: no object");
  return *impl_->object;
}

Eigen::Isometry3d HandWorld::object_pose() const {
  const Impl& m = *impl_;
  if (!m.object_body) throw std::logic_error("object_pose: no object");
  return eig(m.object_body->getWorldTransform()) * m.object_X_OB.inverse();
}

Eigen::Isometry3d HandWorld::pom_pose() const {
  return object_pose() * impl_->object->X_OT * impl_->object->X_TP;
}

void HandWorld::push_object(const Eigen::Vector3d& force_P, const Eigen::Vector3d& torque_P, double duration) {
  Impl& m = *impl_;
  if (!m.object_body) throw std::logic_error("push_object: no object");
  if (!force_P.allFinite() || !torque_P.allFinite() || !(duration >= 0) || !std::isfinite(duration))
    throw std::invalid_argument("push_object: the force, the torque and the duration must be finite (duration >= 0)");
  m.push_force = bt(force_P);
  m.push_torque = bt(torque_P);
  m.push_until = m.t + duration - 0.5 * m.dt;  // whole steps: duration / dt of them
}

void HandWorld::scale_object_friction(double scale) {
  Impl& m = *impl_;
  if (!m.object_body) throw std::logic_error("scale_object_friction: no object");
  if (!(scale >= 0) || !std::isfinite(scale)) throw std::invalid_argument("scale_object_friction: scale must be >= 0");
  m.object_body->setFriction(m.object_friction * scale);
  m.object_body->setSpinningFriction(m.object_spinning_friction * scale);
}

void HandWorld::lengthen_tendon(int tendon, double length) {
  Impl& m = *impl_;
  if (!std::isfinite(length)) throw std::invalid_argument("lengthen_tendon: length must be finite");
  m.slack_shift.at(tendon) += length / model_.tendons.at(tendon).spool_radius;
}

Eigen::Vector3d HandWorld::object_velocity() const {
  const btVector3 v = impl_->object_body->getLinearVelocity();
  return Eigen::Vector3d(v.x(), v.y(), v.z());
}

std::vector<int> HandWorld::object_contacts() const {
  const Impl& m = *impl_;
  std::vector<int> links;
  if (!m.object_body) return links;
  btDispatcher* d = m.world->getDispatcher();
  for (int i = 0; i < d->getNumManifolds(); ++i) {
    const btPersistentManifold* pm = d->getManifoldByIndexInternal(i);
    double sign = 0.0;
    const int link = m.object_manifold_link(pm, &sign);
    if (link < 0) continue;
    bool touching = false;
    for (int c = 0; c < pm->getNumContacts(); ++c)
      touching = touching || pm->getContactPoint(c).getDistance() < 0.0005;
    if (touching) links.push_back(link);
  }
  std::sort(links.begin(), links.end());
  links.erase(std::unique(links.begin(), links.end()), links.end());
  return links;
}

std::vector<HandWorld::ContactForce> HandWorld::object_contact_forces() const {
  const Impl& m = *impl_;
  std::vector<ContactForce> out;
  if (!m.object_body) return out;
  auto e = [](const btVector3& v) { return Eigen::Vector3d(v.x(), v.y(), v.z()); };
  btDispatcher* d = m.world->getDispatcher();
  for (int i = 0; i < d->getNumManifolds(); ++i) {
    const btPersistentManifold* pm = d->getManifoldByIndexInternal(i);
    // The solver pushes body 0 along the normal (on body 1, pointing at body 0) and the
    // friction directions, body 1 the other way.
    double sign = 0.0;
    const int link = m.object_manifold_link(pm, &sign);
    if (link < 0) continue;
    ContactForce sum;
    sum.link = link;
    for (int c = 0; c < pm->getNumContacts(); ++c) {
      const btManifoldPoint& cp = pm->getContactPoint(c);
      const double fn = cp.getAppliedImpulse() / m.dt;
      sum.force_P += sign / m.dt *
                     (e(cp.m_normalWorldOnB) * cp.getAppliedImpulse() +
                      e(cp.m_lateralFrictionDir1) * cp.m_appliedImpulseLateral1 +
                      e(cp.m_lateralFrictionDir2) * cp.m_appliedImpulseLateral2);
      sum.normal_force += fn;
      sum.point_P += fn * e(cp.getPositionWorldOnA() + cp.getPositionWorldOnB()) / 2;
    }
    if (sum.normal_force <= 0.0) continue;
    auto it = std::find_if(out.begin(), out.end(), [&](const ContactForce& f) { return f.link == link; });
    if (it == out.end()) {
      sum.point_P /= sum.normal_force;
      out.push_back(sum);
    } else {
      it->point_P = (it->normal_force * it->point_P + sum.point_P) / (it->normal_force + sum.normal_force);
      it->normal_force += sum.normal_force;
      it->force_P += sum.force_P;
    }
  }
  std::sort(out.begin(), out.end(), [](const ContactForce& a, const ContactForce& b) { return a.link < b.link; });
  return out;
}

}  // namespace ijpf::sim
