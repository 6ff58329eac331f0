# Issue 19: how identify-then-fix and the online estimators fare when the grasp changes part way
# along the path, beside the same paths without the change, as shipped (0.15 mm tolerance, 0.05
# mm spacing), training seeds 1 to 5 (not the held-out 101-110).
# `ijpf sweep sweeps/drift_train.yaml --jobs 2`, then runs/drift-train/report.md.
name: drift-train
scenarios:
  - ../scenarios/drift_twist_heart.yaml
  - ../scenarios/heart_small.yaml
  - ../scenarios/drift_friction_c.yaml
  - ../scenarios/icra_c.yaml
  - ../scenarios/drift_tendon_r.yaml
  - ../scenarios/icra_r.yaml
seeds: 1-5
grid:
  filter.online: [off, rls, kalman, broyden]
