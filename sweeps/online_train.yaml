# Issue 19: identify-then-fix against the online estimators, at the paper's settings (1 mm
# waypoint tolerance, 0.5 mm spacing), on training seeds 1 to 5: a sweep to choose the online
# default on (never on the held-out 101-110). `ijpf sweep sweeps/online_train.yaml --jobs 2`,
# then runs/online-train/report.md.
name: online-train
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
set: {control.tolerance_mm: 1, control.spacing_mm: 0.5}
grid:
  filter.online: [off, rls, kalman, broyden]
