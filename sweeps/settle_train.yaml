# Issue 19, acceptance 1: Algorithm 2 with control.settle_mm (the tolerance at the segment ends,
# an addition to the paper's Algorithm 2) against without it, the ICRA rows at the paper's
# settings otherwise (1 mm tolerance, 0.5 mm spacing), the default estimator, training seeds 1
# to 5 (never the held-out 101-110): for choosing the settle tolerance that settle_heldout.yaml
# reports. `ijpf sweep sweeps/settle_train.yaml --jobs 2`, then runs/settle-train/report.md.
name: settle-train
scenarios:
  - ../scenarios/icra_i.yaml
  - ../scenarios/icra_c.yaml
  - ../scenarios/icra_r.yaml
  - ../scenarios/icra_a.yaml
seeds: 1-5
set: {control.tolerance_mm: 1, control.spacing_mm: 0.5}
grid:
  control.settle_mm: [0, 0.3, 0.15]
