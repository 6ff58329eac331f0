// A convex shape made of convex children: the twin's one contact surface for a URDF's
// <ijpf:convex_union> (docs/hand-description.md). Bullet's types stay inside sim/.
#pragma once

#include <BulletCollision/CollisionShapes/btConvexInternalShape.h>

#include <vector>

namespace ijpf::sim {

// The convex hull of its children, each shrunk by the shape's margin (its core; Bullet adds the
// margin back around the whole). Its support in a direction is the child's support farthest
// along it. Where the children's union is convex (the loader checks it) the hull is that union,
// so a pad touching two children meets one surface and makes one contact manifold, not one a
// child.
class ConvexUnionShape : public btConvexInternalAabbCachingShape {
 public:
  struct Child {
    const btConvexShape* shape = nullptr;  // not owned
    btTransform pose;                      // in this shape's frame
  };
  // `margin` must not exceed any child's (its core would not be the child's shrunk shape).
  // Throws std::invalid_argument for fewer than two children or a margin larger than a child's.
  ConvexUnionShape(std::vector<Child> children, btScalar margin);

  btVector3 localGetSupportingVertexWithoutMargin(const btVector3& dir) const override;
  void batchedUnitVectorGetSupportingVertexWithoutMargin(const btVector3* dirs, btVector3* out,
                                                         int n) const override;
  // The inertia of the bounding box (as Bullet's compound); a link's inertia comes from its URDF.
  void calculateLocalInertia(btScalar mass, btVector3& inertia) const override;
  const char* getName() const override { return "IjpfConvexUnion"; }

 private:
  struct Part {
    const btConvexShape* shape;
    btMatrix3x3 R;    // child frame in this frame
    btVector3 p;
    btScalar extra;   // the child's margin less this shape's: its core grows by it (a sphere's
                      // margin is its radius)
  };
  std::vector<Part> parts_;
};

}  // namespace ijpf::sim
