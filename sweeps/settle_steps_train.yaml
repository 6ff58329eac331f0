# Issue 19, acceptance 1: how long a segment end is held to control.settle_mm before it is
# reached at control.tolerance_mm (control.settle_steps), with settling on as in
# settle_heldout.yaml's settle-0.15 variant, all eight rows, training seeds 1 to 5 (never the
# held-out 101-110). 50 is as good as no limit (control.max_steps_per_waypoint). Only the star
# and the brush moved; the star is settle_star_train.yaml's, on more seeds.
# `ijpf sweep sweeps/settle_steps_train.yaml --jobs 2`, then runs/settle-steps-train/report.md.
name: settle-steps-train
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
  control.settle_steps: [8, 12, 50]
