# Issue 19, acceptance 1: the star with settling at its tips and inner corners (settle_heldout.yaml's
# settle-0.15 variant) on training seeds 21 to 100 (never the held-out 101-110), for choosing
# control.settle_steps: a corner the pear jams short of is pressed until the pear slips out
# unless it is left. 50 is as good as no limit (control.max_steps_per_waypoint).
# `ijpf sweep sweeps/settle_star_train.yaml --jobs 2`, then runs/settle-star-train/report.md.
name: settle-star-train
scenarios:
  - ../scenarios/star_pear.yaml
seeds: 21-100
set: {control.tolerance_mm: 1, control.spacing_mm: 0.5, control.settle_mm: 0.15, filter.estimator: particle, filter.online: kalman, filter.reidentify: true}
grid:
  control.settle_steps: [8, 12, 50]
