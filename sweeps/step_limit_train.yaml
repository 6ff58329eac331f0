# Issue 19, acceptance 1: the largest actuator change in a step (control.max_step_rad) against
# step_result and the path error, with settling on as in settle_heldout.yaml's settle-0.15
# variant, all eight rows, training seeds 1 to 5 (never the held-out 101-110). A finding: no one
# limit met all of acceptance 1 on these seeds, and the default stays 0.02 (BENCHMARKS.md).
# `ijpf sweep sweeps/step_limit_train.yaml --jobs 2`, then runs/step-limit-train/report.md.
name: step-limit-train
scenarios:
  - ../scenarios/icra_i.yaml
  - ../scenarios/icra_c.yaml
  - ../scenarios/icra_r.yaml
  - ../scenarios/icra_a.yaml
  - ../scenarios/heart_big.yaml
  - ../scenarios/heart_small.yaml
  - ../scenarios/star_pear.yaml
  - ../scenarios/brush.yaml
seeds: 1-5
set: {control.tolerance_mm: 1, control.spacing_mm: 0.5, control.settle_mm: 0.15, filter.estimator: particle, filter.online: kalman, filter.reidentify: true}
grid:
  control.max_step_rad: [0.02, 0.025, 0.03]
