# Issue 19, acceptance 2: the estimators side by side on Table II at the paper's settings (1 mm
# waypoint tolerance, 0.5 mm spacing), held-out seeds 101 to 110. Every variant names its
# estimator, online updating and trigger, so the table does not depend on the shipped defaults.
# `ijpf sweep sweeps/estimators_heldout.yaml --jobs 2`, then runs/estimators-heldout/report.md.
# Seeds 101-110 are held out: report on them, never choose a setting on them.
name: estimators-heldout
scenarios:
  - ../scenarios/icra_i.yaml
  - ../scenarios/icra_c.yaml
  - ../scenarios/icra_r.yaml
  - ../scenarios/icra_a.yaml
  - ../scenarios/heart_big.yaml
  - ../scenarios/heart_small.yaml
  - ../scenarios/star_pear.yaml
  - ../scenarios/brush.yaml
seeds: 101-110
set: {control.tolerance_mm: 1, control.spacing_mm: 0.5}
variants:
  fixed: {filter.estimator: particle, filter.online: off, filter.reidentify: false}          # identify, then fix J^+ (the paper's Algorithm 2)
  fixed-reid: {filter.estimator: particle, filter.online: off, filter.reidentify: true}      # the same, re-identified on the trigger
  rls: {filter.estimator: particle, filter.online: rls, filter.reidentify: true}
  kalman: {filter.estimator: particle, filter.online: kalman, filter.reidentify: true}
  broyden: {filter.estimator: particle, filter.online: broyden, filter.reidentify: true}
  particle: {filter.estimator: particle, filter.online: particle, filter.reidentify: true}   # the posterior particle filter learning on, forgetting as rls
  algorithm1: {filter.estimator: paper, filter.online: off, filter.reidentify: false}       # Algorithm 1 exactly as printed, then fixed
  algorithm1-anyway: {filter.estimator: paper, filter.online: off, filter.reidentify: false, control.require_converged: false}  # its path run although it did not converge
