# Issue 19: re-identification on the trigger with J^+ fixed after identification (filter.online:
# off), at the paper's settings (1 mm waypoint tolerance, 0.5 mm spacing), training seeds 1 to 5
# (never the held-out 101-110): off, every converged re-identification adopted, and one adopted
# only if it predicts the trigger window's steps better than the J^+ in use (the default).
# `ijpf sweep sweeps/reid_fixed_train.yaml --jobs 2`, then runs/reid-fixed-train/report.md.
name: reid-fixed-train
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
set: {control.tolerance_mm: 1, control.spacing_mm: 0.5, filter.online: off}
variants:
  off: {filter.reidentify: false}
  always: {filter.reidentify: true, filter.reid_adopt: always}
  better: {filter.reidentify: true, filter.reid_adopt: better}
