// Bullet's multibody sequential-impulse solver with the friction cone projected algebraically.
// Internal to ijpf::sim: Bullet's types stay inside sim/ (tests/sim includes it directly).
#pragma once

#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>

#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <cmath>

namespace ijpf::sim {

// Projects a pair of tangential impulses (a, b) at one contact onto the friction disc of radius
// limit_a (for a) and limit_b (for b), both mu * normal impulse, when it lies outside:
//   (a, b) -> (limit_a * a / r, limit_b * b / r),  r = |(a, b)|.
// Inside the disc (a^2 + b^2 < limit_a * limit_b) nothing is clipped. This is the projection
// Bullet's btMultiBodyConstraintSolver makes through theta = atan2(a, b) and
// (|limit_a sin theta|, |limit_b cos theta|): sin(atan2(a, b)) = a / r and cos(atan2(a, b)) = b / r,
// so the two differ only in rounding. Returns the clip bounds as magnitudes (|a| is clamped to
// bound_a, |b| to bound_b), and false when the pair is inside the disc (no bound applies).
// A zero normal impulse gives a disc of radius 0: both bounds 0.
inline bool friction_disc_bounds(double a, double b, double limit_a, double limit_b, double* bound_a,
                                 double* bound_b) {
  if (!(a * a + b * b >= limit_a * limit_b)) return false;
  const double r = std::sqrt(a * a + b * b);
  if (r > 0.0) {
    *bound_a = std::fabs(limit_a) * (std::fabs(a) / r);
    *bound_b = std::fabs(limit_b) * (std::fabs(b) / r);
  } else {  // both impulses 0, on a disc of radius 0 (atan2(0, 0) = 0 in Bullet's form)
    *bound_a = 0.0;
    *bound_b = std::fabs(limit_b);
  }
  return true;
}

// btMultiBodyConstraintSolver, with one change: the two tangential friction rows of a contact are
// projected onto their friction disc by friction_disc_bounds (a square root and two divisions)
// instead of Bullet's atan2, sin and cos (7.8% of a whole run in perf, BENCHMARKS.md issue 15).
// Everything else is Bullet 3.24's algorithm. solveSingleIteration is re-implemented only because
// the cone projection (resolveConeFrictionConstraintRows) is not virtual: the rows are visited in
// Bullet's order (the rigid-body rows, the multibody non-contact rows alternating direction,
// normal contact rows, spinning friction, torsional pairs, tangential pairs), and each row is
// resolved as Bullet's resolveSingleConstraintRowGeneric resolves it. With `use_atan2` the
// projection is Bullet's too, and the solver reproduces the stock one bit for bit (a test): that
// checks the re-implemented iteration.
class ConeFrictionSolver : public btMultiBodyConstraintSolver {
 public:
  explicit ConeFrictionSolver(bool use_atan2 = false) : use_atan2_(use_atan2) {}

 protected:
  btScalar solveSingleIteration(int iteration, btCollisionObject** bodies, int numBodies,
                                btPersistentManifold** manifoldPtr, int numManifolds,
                                btTypedConstraint** constraints, int numConstraints,
                                const btContactSolverInfo& infoGlobal, btIDebugDraw* debugDrawer) override;

 private:
  // One row, its impulse clamped to [m_lowerLimit, m_upperLimit]: Bullet's
  // resolveSingleConstraintRowGeneric. Returns the row's velocity change (Bullet's residual).
  btScalar resolve_row(btMultiBodySolverConstraint& c);
  // One tangential (or torsional) pair of rows of a contact, solved together in its cone.
  // Returns the pair's velocity change.
  btScalar resolve_pair(btMultiBodySolverConstraint& ca, btMultiBodySolverConstraint& cb);
  // The impulse row c would take unclamped: c's current impulse plus the change that zeroes its
  // velocity error against the deltas gathered so far.
  btScalar unclamped_delta(const btMultiBodySolverConstraint& c);
  void apply(const btMultiBodySolverConstraint& c, btScalar delta_impulse);
  // dv += u * delta_impulse over the body's velocity entries (the solver's copy).
  void add_delta_v(const btScalar* u, btScalar delta_impulse, int index, const btMultiBody* body);
  // The first velocity entry a row can change. A fixed base does not move: its six entries are
  // zero in every row's unit-impulse response, so in the solver's velocity deltas too, and the
  // sums skip them (0 for a floating base). The terms left out are exact zeros, so no bit changes
  // (the atan2 test checks it).
  static int first_dof(const btMultiBody* body) { return body->hasFixedBase() ? 6 : 0; }

  bool use_atan2_;
};

}  // namespace ijpf::sim
