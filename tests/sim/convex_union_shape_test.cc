// The twin's joined collision shape (sim/src/convex_union_shape.h) as Bullet's GJK sees it:
// distances from it are the distances from the nearest of its children, from geometry, where
// their union is convex; where it is not, GJK sees the hull (why the loader checks).
#include <gtest/gtest.h>

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkEpa2.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkEpaPenetrationDepthSolver.h>
#include <BulletCollision/NarrowPhaseCollision/btGjkPairDetector.h>
#include <BulletCollision/NarrowPhaseCollision/btPointCollector.h>
#include <BulletCollision/NarrowPhaseCollision/btVoronoiSimplexSolver.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <stdexcept>

#include "convex_union_shape.h"
#include "ijpf/sim/object_model.h"

namespace ijpf::sim {
namespace {

constexpr double kMargin = 0.001;  // the twin's (hand_world.cc)
constexpr double kProbe = 0.0005;  // radius of the probe sphere

btTransform bt_pose(const Eigen::Isometry3d& X) {
  const Eigen::Quaterniond q(X.linear());
  return btTransform(btQuaternion(q.x(), q.y(), q.z(), q.w()),
                     btVector3(X.translation().x(), X.translation().y(), X.translation().z()));
}

// A shape as the twin makes it: its URDF size, Bullet's 1 mm margin (a box or cylinder is its
// core, shrunk by the margin, with the margin around it; a sphere's margin is its radius).
std::unique_ptr<btConvexShape> bullet_shape(const CollisionShape& s) {
  std::unique_ptr<btConvexShape> b;
  switch (s.kind) {
    case CollisionShape::Kind::kBox:
      b = std::make_unique<btBoxShape>(btVector3(s.size.x() / 2, s.size.y() / 2, s.size.z() / 2));
      break;
    case CollisionShape::Kind::kCylinder:
      b = std::make_unique<btCylinderShapeZ>(btVector3(s.size.x(), s.size.y(), s.size.z() / 2));
      break;
    case CollisionShape::Kind::kSphere: b = std::make_unique<btSphereShape>(s.size.x()); break;
  }
  b->setMargin(kMargin);
  return b;
}

// The shape's core: shrunk by the margin (a sphere shrinks by it too).
CollisionShape core(CollisionShape s) {
  if (s.kind == CollisionShape::Kind::kBox) s.size -= Eigen::Vector3d::Constant(2 * kMargin);
  if (s.kind == CollisionShape::Kind::kCylinder) s.size -= Eigen::Vector3d(kMargin, kMargin, 2 * kMargin);
  if (s.kind == CollisionShape::Kind::kSphere) s.size -= Eigen::Vector3d::Constant(kMargin);
  return s;
}

// Bullet's GJK-EPA solver between the shapes' cores (without margins), to a point: exact to
// round-off on boxes and cylinders.
double core_distance(const btConvexShape& a, const btTransform& Xa, const btVector3& probe) {
  btSphereShape point(kProbe);
  btGjkEpaSolver2::sResults r;
  EXPECT_TRUE(btGjkEpaSolver2::Distance(&a, Xa, &point, btTransform(btQuaternion::getIdentity(), probe),
                                        btVector3(1, 0, 0), r));
  return r.distance;
}

// The pair detector the twin's contacts come from (Bullet's convex-convex algorithm), margins
// included. It stops short on curved shapes: on the neck cylinder alone it is up to 0.1 mm off at
// these distances, so it is held to its children's error, not to geometry.
double gjk_distance(const btConvexShape& a, const btTransform& Xa, const btVector3& probe) {
  btSphereShape sphere(kProbe);
  btVoronoiSimplexSolver simplex;
  btGjkEpaPenetrationDepthSolver epa;
  btGjkPairDetector gjk(&a, &sphere, &simplex, &epa);
  btGjkPairDetector::ClosestPointInput in;
  in.m_transformA = Xa;
  in.m_transformB = btTransform(btQuaternion::getIdentity(), probe);
  btPointCollector out;
  gjk.getClosestPoints(in, out, nullptr);
  EXPECT_TRUE(out.m_hasResult);
  return out.m_distance;
}

// The union of `shapes` (link frame) as one ConvexUnionShape, placed as the twin places it
// (at the shapes' mean position), and the rounded shapes' distance from geometry: the nearest
// core's, less the margin and the probe's radius.
struct Joined {
  std::vector<std::unique_ptr<btConvexShape>> children;
  std::unique_ptr<ConvexUnionShape> shape;
  btTransform X_LU;
  std::vector<CollisionShape> cores;

  explicit Joined(const std::vector<CollisionShape>& shapes) {
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const CollisionShape& s : shapes) centre += s.X_LS.translation() / shapes.size();
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = centre;
    X_LU = bt_pose(X);
    std::vector<ConvexUnionShape::Child> parts;
    for (const CollisionShape& s : shapes) {
      children.push_back(bullet_shape(s));
      parts.push_back({children.back().get(), bt_pose(X.inverse() * s.X_LS)});
      poses.push_back(parts.back().pose);
      cores.push_back(core(s));
    }
    shape = std::make_unique<ConvexUnionShape>(parts, kMargin);
  }
  double geometry_distance(const Eigen::Vector3d& p) const {
    double d = std::numeric_limits<double>::infinity();
    for (const CollisionShape& c : cores) d = std::min(d, distance_outside(c, p));
    return d - kMargin - kProbe;
  }
  // The joined shape's core from GJK-EPA, and the cores' from geometry (the nearest's).
  double bullet_core_distance(const Eigen::Vector3d& p) const {
    return core_distance(*shape, X_LU, btVector3(p.x(), p.y(), p.z()));
  }
  double geometry_core_distance(const Eigen::Vector3d& p) const {
    return geometry_distance(p) + kMargin + kProbe;
  }
  double bullet_distance(const Eigen::Vector3d& p) const {
    return gjk_distance(*shape, X_LU, btVector3(p.x(), p.y(), p.z()));
  }
  // The nearest child's GJK distance, each child alone.
  double children_distance(const Eigen::Vector3d& p) const {
    double d = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < children.size(); ++i)
      d = std::min(d, gjk_distance(*children[i], X_LU * poses[i], btVector3(p.x(), p.y(), p.z())));
    return d;
  }
  std::vector<btTransform> poses;
};

// Probes around the shapes, 1 to 10 mm outside them (seeded).
std::vector<Eigen::Vector3d> probes(const Joined& j, int n) {
  btVector3 lo, hi;
  j.shape->getAabb(j.X_LU, lo, hi);
  std::mt19937_64 rng(20261222);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Eigen::Vector3d> out;
  while (static_cast<int>(out.size()) < n) {
    Eigen::Vector3d p;
    for (int i = 0; i < 3; ++i) p[i] = lo[i] - 0.01 + (hi[i] - lo[i] + 0.02) * u(rng);
    const double d = j.geometry_distance(p);
    if (d > 0.001 && d < 0.01) out.push_back(p);
  }
  return out;
}

// On 2,000 probes: the joined core's distance is the nearest child core's, from geometry, to
// round-off except by the sliver the hull fills between cores that meet tangentially (never
// less: the hull holds the union); and the twin's pair detector, margins included, is as near
// geometry on the joined shape as on its children alone, plus the sliver.
void check_distances(const Joined& j, double sliver) {
  int exact = 0;
  double child_error = 0, union_error = 0;
  const std::vector<Eigen::Vector3d> ps = probes(j, 2000);
  for (const Eigen::Vector3d& p : ps) {
    const double err = j.geometry_core_distance(p) - j.bullet_core_distance(p);
    EXPECT_GE(err, -1e-9) << p.transpose();
    EXPECT_LE(err, sliver + 1e-9) << p.transpose();
    if (std::abs(err) < 1e-9) ++exact;
    child_error = std::max(child_error, std::abs(j.children_distance(p) - j.geometry_distance(p)));
    union_error = std::max(union_error, std::abs(j.bullet_distance(p) - j.geometry_distance(p)));
  }
  EXPECT_GT(exact, 0.95 * ps.size());
  EXPECT_LE(union_error, child_error + sliver + 1e-9);
}

// Two of the Table II pear's collision shapes, by name.
std::vector<CollisionShape> pear_shapes(const std::string& a, const std::string& b) {
  const ObjectModel pear = load_object_model(IJPF_SOURCE_DIR "/urdf/objects/yellow_pear.urdf");
  std::vector<CollisionShape> out;
  for (const CollisionShape& s : pear.link.shapes)
    if (s.name == a || s.name == b) out.push_back(s);
  if (out.size() != 2) throw std::runtime_error("yellow_pear.urdf has no collisions '" + a + "' and '" + b + "'");
  return out;
}

// The pear's waist box and neck cylinder: their union is convex (a box with a round end). The
// cores' union is not quite: next to the box core's corner, the neck's core (radius 13 mm, 1 mm
// off) falls r - sqrt(r^2 - 1 mm^2) = 0.0385 mm short of the box core's 13 mm, a sliver the hull
// fills. Everywhere else the distances agree to round-off.
TEST(ConvexUnionShape, GjkDistancesAreTheNearestChildsOnThePearsWaistAndNeck) {
  const Joined j(pear_shapes("waist", "neck"));
  const double sliver = 0.013 - std::sqrt(0.013 * 0.013 - kMargin * kMargin);
  check_distances(j, sliver);
}

// A fingertip: a cylinder and a sphere of its radius on its end (a sphere's core is a point in
// Bullet, its margin its radius; the union shrinks it by the union's margin instead).
TEST(ConvexUnionShape, GjkDistancesAreTheNearestChildsWithASphere) {
  CollisionShape cyl, sphere;
  cyl.kind = CollisionShape::Kind::kCylinder;
  cyl.size = Eigen::Vector3d(0.008, 0.008, 0.040);
  sphere.kind = CollisionShape::Kind::kSphere;
  sphere.size = Eigen::Vector3d::Constant(0.008);
  sphere.X_LS.translation() = Eigen::Vector3d(0, 0, 0.020);
  // Tilted and moved, so the children's poses are not the identity.
  const Eigen::Isometry3d X = Eigen::Translation3d(0.003, -0.002, 0.01) *
                              Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized());
  cyl.X_LS = X * cyl.X_LS;
  sphere.X_LS = X * sphere.X_LS;
  const Joined j({cyl, sphere});
  const double sliver = 0.007 - std::sqrt(0.007 * 0.007 - kMargin * kMargin);  // as above
  check_distances(j, sliver);
}

// The pear's body and waist: the body (radius 19 mm) is wider than the box (14 mm), so their
// union has a dent, up to 2.62 mm deep under the line from the body to the box's corner. GJK
// sees the hull: a probe in the dent is millimetres nearer the joined shape than either shape.
TEST(ConvexUnionShape, GjkSeesTheHullWhereTheUnionIsNotConvex) {
  const Joined j(pear_shapes("body", "waist"));
  // On the line from the body's tangent point (-7.29, 18.63) mm to the box corner (16, 14) mm.
  const Eigen::Vector3d p(0.0044, 0.0163 + kMargin + kProbe + 0.0002, 0.0);
  EXPECT_LT(j.bullet_distance(p), j.geometry_distance(p) - 0.0015);
}

TEST(ConvexUnionShape, RefusesOneChildAndAMarginLargerThanAChilds) {
  btBoxShape box(btVector3(0.01, 0.01, 0.01));
  box.setMargin(kMargin);
  EXPECT_THROW(ConvexUnionShape({{&box, btTransform::getIdentity()}}, kMargin), std::invalid_argument);
  EXPECT_THROW(ConvexUnionShape({{&box, btTransform::getIdentity()}, {&box, btTransform::getIdentity()}}, 2 * kMargin),
               std::invalid_argument);
}

}  // namespace
}  // namespace ijpf::sim
