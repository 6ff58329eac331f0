#include "cone_friction_solver.h"

#include <BulletDynamics/ConstraintSolver/btSolverBody.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>

#include <algorithm>

namespace ijpf::sim {
namespace {

void mark_moved(const btMultiBodySolverConstraint& c) {
  if (c.m_multiBodyA) c.m_multiBodyA->setPosUpdated(false);
  if (c.m_multiBodyB) c.m_multiBodyB->setPosUpdated(false);
}

}  // namespace

btScalar ConeFrictionSolver::solveSingleIteration(int iteration, btCollisionObject** bodies, int numBodies,
                                                  btPersistentManifold** manifoldPtr, int numManifolds,
                                                  btTypedConstraint** constraints, int numConstraints,
                                                  const btContactSolverInfo& info, btIDebugDraw* debugDrawer) {
  // Rows between rigid bodies only (none on the twin, whose hand is multibodies).
  btScalar residual = btSequentialImpulseConstraintSolver::solveSingleIteration(
      iteration, bodies, numBodies, manifoldPtr, numManifolds, constraints, numConstraints, info, debugDrawer);

  // Joint limits and other non-contact rows, alternating direction each iteration.
  btScalar non_contact = 0;
  const int n_nc = m_multiBodyNonContactConstraints.size();
  for (int k = 0; k < info.m_numNonContactInnerIterations; ++k) {
    non_contact = 0;
    for (int j = 0; j < n_nc; ++j) {
      btMultiBodySolverConstraint& c = m_multiBodyNonContactConstraints[(iteration & 1) ? j : n_nc - 1 - j];
      const btScalar r = resolve_row(c);
      non_contact = std::max(non_contact, r * r);
      mark_moved(c);
    }
  }
  residual = std::max(residual, non_contact);

  // Normal contact rows. Bullet visits them (and the friction rows) even past m_numIterations,
  // resolving none; the same here.
  const bool solve = iteration < info.m_numIterations;
  for (int j = 0; j < m_multiBodyNormalContactConstraints.size(); ++j) {
    btMultiBodySolverConstraint& c = m_multiBodyNormalContactConstraints[j];
    const btScalar r = solve ? resolve_row(c) : btScalar(0);
    residual = std::max(residual, r * r);
    mark_moved(c);
  }
  if (!solve) return residual;

  // Friction bounded by mu times the contact's normal impulse of this iteration.
  auto normal_of = [this](const btMultiBodySolverConstraint& c) {
    return m_multiBodyNormalContactConstraints[c.m_frictionIndex].m_appliedImpulse;
  };
  auto bound = [](btMultiBodySolverConstraint& c, btScalar normal) {
    c.m_lowerLimit = -(c.m_friction * normal);
    c.m_upperLimit = c.m_friction * normal;
  };
  const bool cone = (info.m_solverMode & SOLVER_USE_2_FRICTION_DIRECTIONS) &&
                    !(info.m_solverMode & SOLVER_DISABLE_IMPLICIT_CONE_FRICTION);
  if (!cone) {  // each tangential row in its own interval
    for (int j = 0; j < m_multiBodyFrictionContactConstraints.size(); ++j) {
      btMultiBodySolverConstraint& c = m_multiBodyFrictionContactConstraints[j];
      const btScalar normal = normal_of(c);
      if (normal > btScalar(0)) {
        bound(c, normal);
        const btScalar r = resolve_row(c);
        residual = std::max(residual, r * r);
        mark_moved(c);
      }
    }
    return residual;
  }

  // Spinning friction about the normal: one row per contact, in its interval.
  for (int j = 0; j < m_multiBodySpinningFrictionContactConstraints.size(); ++j) {
    btMultiBodySolverConstraint& c = m_multiBodySpinningFrictionContactConstraints[j];
    const btScalar normal = normal_of(c);
    if (normal > btScalar(0)) {
      bound(c, normal);
      const btScalar r = resolve_row(c);
      residual = std::max(residual, r * r);
      mark_moved(c);
    }
  }
  // Rolling friction: two rows per contact, in their cone (none on the twin: no rolling friction).
  // Pairs whose two rows belong to different contacts are skipped, as Bullet does.
  for (int j = 0; j + 1 < m_multiBodyTorsionalFrictionContactConstraints.size(); j += 2) {
    btMultiBodySolverConstraint& ca = m_multiBodyTorsionalFrictionContactConstraints[j];
    btMultiBodySolverConstraint& cb = m_multiBodyTorsionalFrictionContactConstraints[j + 1];
    const btScalar normal = normal_of(ca);
    if (!(normal > btScalar(0)) || ca.m_frictionIndex != cb.m_frictionIndex) continue;
    bound(ca, normal);
    bound(cb, normal);
    const btScalar r = resolve_pair(ca, cb);
    residual = std::max(residual, r * r);
    mark_moved(ca);
    mark_moved(cb);
  }
  // Tangential friction: two rows per contact, in their cone, whatever the normal impulse (a
  // contact that pushes nothing gets a cone of radius 0, which zeroes its friction).
  for (int j = 0; j + 1 < m_multiBodyFrictionContactConstraints.size(); j += 2) {
    btMultiBodySolverConstraint& ca = m_multiBodyFrictionContactConstraints[j];
    btMultiBodySolverConstraint& cb = m_multiBodyFrictionContactConstraints[j + 1];
    if (ca.m_frictionIndex != cb.m_frictionIndex) continue;
    const btScalar normal = normal_of(ca);
    bound(ca, normal);
    bound(cb, normal);
    const btScalar r = resolve_pair(ca, cb);
    residual = std::max(residual, r * r);
    mark_moved(ca);
    mark_moved(cb);
  }
  return residual;
}

btScalar ConeFrictionSolver::resolve_row(btMultiBodySolverConstraint& c) {
  btScalar delta = unclamped_delta(c);
  const btScalar sum = btScalar(c.m_appliedImpulse) + delta;
  if (sum < c.m_lowerLimit) {
    delta = c.m_lowerLimit - c.m_appliedImpulse;
    c.m_appliedImpulse = c.m_lowerLimit;
  } else if (sum > c.m_upperLimit) {
    delta = c.m_upperLimit - c.m_appliedImpulse;
    c.m_appliedImpulse = c.m_upperLimit;
  } else {
    c.m_appliedImpulse = sum;
  }
  apply(c, delta);
  return delta / c.m_jacDiagABInv;
}

// unclamped_delta and apply write a row's two sides out in full, A then B, as Bullet does. They
// are the solver's inner loop: a helper taking one side (its multibody, indices and vectors in a
// struct) gave the same bits but made `bench twin` 1.2 times slower (2026-12-22, AMD EPYC).
btScalar ConeFrictionSolver::unclamped_delta(const btMultiBodySolverConstraint& c) {
  btScalar delta = c.m_rhs - btScalar(c.m_appliedImpulse) * c.m_cfm;
  // The row's velocity from the deltas applied so far: J . dv on a multibody side, the normal and
  // lever arm against a rigid body's delta velocities on the other.
  btScalar v_a = 0, v_b = 0;
  if (c.m_multiBodyA) {
    const int n = c.m_multiBodyA->getNumDofs() + 6;
    const btScalar* J = &m_data.m_jacobians[c.m_jacAindex];
    const btScalar* dv = &m_data.m_deltaVelocities[c.m_deltaVelAindex];
    for (int i = first_dof(c.m_multiBodyA); i < n; ++i) v_a += J[i] * dv[i];
  } else if (c.m_solverBodyIdA >= 0) {
    btSolverBody& s = m_tmpSolverBodyPool[c.m_solverBodyIdA];
    v_a += c.m_contactNormal1.dot(s.internalGetDeltaLinearVelocity()) +
           c.m_relpos1CrossNormal.dot(s.internalGetDeltaAngularVelocity());
  }
  if (c.m_multiBodyB) {
    const int n = c.m_multiBodyB->getNumDofs() + 6;
    const btScalar* J = &m_data.m_jacobians[c.m_jacBindex];
    const btScalar* dv = &m_data.m_deltaVelocities[c.m_deltaVelBindex];
    for (int i = first_dof(c.m_multiBodyB); i < n; ++i) v_b += J[i] * dv[i];
  } else if (c.m_solverBodyIdB >= 0) {
    btSolverBody& s = m_tmpSolverBodyPool[c.m_solverBodyIdB];
    v_b += c.m_contactNormal2.dot(s.internalGetDeltaLinearVelocity()) +
           c.m_relpos2CrossNormal.dot(s.internalGetDeltaAngularVelocity());
  }
  delta -= v_a * c.m_jacDiagABInv;  // m_jacDiagABInv: the row's inverse effective mass
  delta -= v_b * c.m_jacDiagABInv;
  return delta;
}

void ConeFrictionSolver::add_delta_v(const btScalar* u, btScalar delta_impulse, int index, const btMultiBody* body) {
  btScalar* dv = &m_data.m_deltaVelocities[index];
  const int n = body->getNumDofs() + 6;
  for (int i = first_dof(body); i < n; ++i) dv[i] += u[i] * delta_impulse;
}

void ConeFrictionSolver::apply(const btMultiBodySolverConstraint& c, btScalar delta_impulse) {
  if (c.m_multiBodyA) {
    btScalar* u = &m_data.m_deltaVelocitiesUnitImpulse[c.m_jacAindex];
    add_delta_v(u, delta_impulse, c.m_deltaVelAindex, c.m_multiBodyA);
    c.m_multiBodyA->applyDeltaVeeMultiDof2(u, delta_impulse);  // Bullet updates velocities as it goes
  } else if (c.m_solverBodyIdA >= 0) {
    btSolverBody& s = m_tmpSolverBodyPool[c.m_solverBodyIdA];
    s.internalApplyImpulse(c.m_contactNormal1 * s.internalGetInvMass(), c.m_angularComponentA, delta_impulse);
  }
  if (c.m_multiBodyB) {
    btScalar* u = &m_data.m_deltaVelocitiesUnitImpulse[c.m_jacBindex];
    add_delta_v(u, delta_impulse, c.m_deltaVelBindex, c.m_multiBodyB);
    c.m_multiBodyB->applyDeltaVeeMultiDof2(u, delta_impulse);
  } else if (c.m_solverBodyIdB >= 0) {
    btSolverBody& s = m_tmpSolverBodyPool[c.m_solverBodyIdB];
    s.internalApplyImpulse(c.m_contactNormal2 * s.internalGetInvMass(), c.m_angularComponentB, delta_impulse);
  }
}

btScalar ConeFrictionSolver::resolve_pair(btMultiBodySolverConstraint& ca, btMultiBodySolverConstraint& cb) {
  // Both rows against the same velocities: b's change first, as Bullet computes it, then a's.
  btScalar delta_b = unclamped_delta(cb);
  btScalar delta_a = unclamped_delta(ca);
  const btScalar sum_a = btScalar(ca.m_appliedImpulse) + delta_a;
  const btScalar sum_b = btScalar(cb.m_appliedImpulse) + delta_b;

  btScalar bound_a = 0, bound_b = 0;
  bool outside;
  if (use_atan2_) {  // Bullet's form
    outside = sum_a * sum_a + sum_b * sum_b >= ca.m_lowerLimit * cb.m_lowerLimit;
    if (outside) {
      const btScalar theta = std::atan2(sum_a, sum_b);
      bound_a = std::fabs(ca.m_lowerLimit * std::sin(theta));
      bound_b = std::fabs(cb.m_lowerLimit * std::cos(theta));
    }
  } else {
    outside = friction_disc_bounds(sum_a, sum_b, ca.m_lowerLimit, cb.m_lowerLimit, &bound_a, &bound_b);
  }

  // Clamp each row to its bound; a row left inside keeps its unclamped change.
  auto clamp = [outside](btMultiBodySolverConstraint& c, btScalar sum, btScalar bound, btScalar* delta) {
    if (outside && sum < -bound) {
      *delta = -bound - c.m_appliedImpulse;
      c.m_appliedImpulse = -bound;
    } else if (outside && sum > bound) {
      *delta = bound - c.m_appliedImpulse;
      c.m_appliedImpulse = bound;
    } else {
      c.m_appliedImpulse = sum;
    }
  };
  clamp(ca, sum_a, bound_a, &delta_a);
  clamp(cb, sum_b, bound_b, &delta_b);

  apply(ca, delta_a);
  apply(cb, delta_b);
  return delta_a / ca.m_jacDiagABInv + delta_b / cb.m_jacDiagABInv;
}

}  // namespace ijpf::sim
