# Issue 19, acceptance 1: Table II on held-out seeds 101 to 110 with the default estimator, at
# the paper's settings (1 mm tolerance, 0.5 mm spacing) and with one setting that differs from
# them: control.settle_mm 0.15, the tolerance at the segment ends (an addition to Algorithm 2),
# chosen on training seeds 1 to 5 (sweeps/settle_train.yaml). Every variant names its keys.
# `ijpf sweep sweeps/settle_heldout.yaml --jobs 2`, then runs/settle-heldout/report.md.
# Seeds 101-110 are held out: report on them, never choose a setting on them.
name: settle-heldout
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
set: {control.tolerance_mm: 1, control.spacing_mm: 0.5, filter.estimator: particle, filter.online: kalman, filter.reidentify: true}
variants:
  paper: {control.settle_mm: 0}
  settle-0.15: {control.settle_mm: 0.15}
