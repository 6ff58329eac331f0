# Issue 19: the Kalman filter on J^+ along the path, its settings searched on training seeds 1 to 5
# (never on the held-out 101-110), at the paper's settings (1 mm waypoint tolerance, 0.5 mm
# spacing), the trigger on. `ijpf sweep sweeps/kalman_train.yaml --jobs 2`, then
# runs/kalman-train/report.md.
name: kalman-train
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
set: {control.tolerance_mm: 1, control.spacing_mm: 0.5, filter.online: kalman, filter.reidentify: true}
grid:
  filter.online_process_std: [0.5, 1, 2, 4, 8]
  filter.online_min_move_mm: [0.02, 0.05]
