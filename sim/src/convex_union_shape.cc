#include "convex_union_shape.h"

#include <stdexcept>
#include <string>

namespace ijpf::sim {

ConvexUnionShape::ConvexUnionShape(std::vector<Child> children, btScalar margin) {
  m_shapeType = CUSTOM_CONVEX_SHAPE_TYPE;
  if (children.size() < 2)
    throw std::invalid_argument("ConvexUnionShape: needs at least two children; got " +
                                std::to_string(children.size()));
  for (const Child& c : children) {
    if (c.shape == nullptr) throw std::invalid_argument("ConvexUnionShape: a child is null");
    const btScalar extra = c.shape->getMargin() - margin;
    if (extra < 0)
      throw std::invalid_argument("ConvexUnionShape: margin " + std::to_string(margin) +
                                  " exceeds a child's (" + std::to_string(c.shape->getMargin()) + ")");
    parts_.push_back(Part{c.shape, c.pose.getBasis(), c.pose.getOrigin(), extra});
  }
  setMargin(margin);
  recalcLocalAabb();
}

btVector3 ConvexUnionShape::localGetSupportingVertexWithoutMargin(const btVector3& dir) const {
  btVector3 best(0, 0, 0);
  btScalar best_dot = -BT_LARGE_FLOAT;
  btScalar length = -1;  // |dir|, computed once if a child's core grows
  for (const Part& part : parts_) {
    const btVector3 d = dir * part.R;  // R^T dir: the direction in the child's frame
    btVector3 s = part.R * part.shape->localGetSupportVertexWithoutMarginNonVirtual(d) + part.p;
    if (part.extra > 0) {
      if (length < 0) length = dir.length();
      if (length > SIMD_EPSILON) s += dir * (part.extra / length);
    }
    const btScalar dot = s.dot(dir);
    if (dot > best_dot) best_dot = dot, best = s;
  }
  return best;
}

void ConvexUnionShape::batchedUnitVectorGetSupportingVertexWithoutMargin(const btVector3* dirs,
                                                                         btVector3* out,
                                                                         int n) const {
  for (int i = 0; i < n; ++i) out[i] = localGetSupportingVertexWithoutMargin(dirs[i]);
}

void ConvexUnionShape::calculateLocalInertia(btScalar mass, btVector3& inertia) const {
  btVector3 lo, hi;
  getCachedLocalAabb(lo, hi);
  const btVector3 e = hi - lo;
  inertia = mass / btScalar(12) *
            btVector3(e.y() * e.y() + e.z() * e.z(), e.x() * e.x() + e.z() * e.z(),
                      e.x() * e.x() + e.y() * e.y());
}

}  // namespace ijpf::sim
