# Issue 19, acceptances 2 and 3: the drift scenarios beside their base rows, as shipped (0.15 mm
# tolerance, 0.05 mm spacing), held-out seeds 101 to 110: J^+ fixed after identification, the
# same re-identified on the trigger, each online estimator with the trigger (kalman: the default),
# and Algorithm 1 as printed, then fixed.
# Every variant names its keys, so the table does not depend on the shipped defaults.
# `ijpf sweep sweeps/drift_heldout.yaml --jobs 2`, then runs/drift-heldout/report.md.
# Seeds 101-110 are held out: report on them, never choose a setting on them.
name: drift-heldout
scenarios:
  - ../scenarios/drift_twist_heart.yaml
  - ../scenarios/heart_small.yaml
  - ../scenarios/drift_friction_c.yaml
  - ../scenarios/icra_c.yaml
  - ../scenarios/drift_tendon_r.yaml
  - ../scenarios/icra_r.yaml
seeds: 101-110
variants:
  fixed: {filter.online: off, filter.reidentify: false}
  fixed-reid: {filter.online: off, filter.reidentify: true}
  kalman: {filter.online: kalman, filter.reidentify: true}
  rls: {filter.online: rls, filter.reidentify: true}
  broyden: {filter.online: broyden, filter.reidentify: true}
  particle: {filter.online: particle, filter.reidentify: true}
  algorithm1: {filter.estimator: paper, filter.online: off, filter.reidentify: false}   # Algorithm 1 exactly as printed, then fixed
