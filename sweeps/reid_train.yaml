# Issue 19: does re-identification on the trigger help or cost the default (kalman) on the eight
# Table II scenarios as shipped (0.15 mm tolerance, 0.05 mm spacing)? Training seeds 1 to 5 (never
# the held-out 101-110). `ijpf sweep sweeps/reid_train.yaml --jobs 2`, then
# runs/reid-train/report.md.
name: reid-train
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
set: {filter.online: kalman}
grid:
  filter.reidentify: [true, false]
