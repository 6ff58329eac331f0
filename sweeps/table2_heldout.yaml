# Table II of the paper on the twin over the held-out seeds (issue 13's evaluation as a sweep):
# the eight Table II scenarios, seeds 101 to 110, at the paper's waypoint tolerance and spacing
# and as shipped. `ijpf sweep sweeps/table2_heldout.yaml --jobs 2`, then runs/table2-heldout/report.md.
# Seeds 101-110 are held out: report on them, never choose a setting on them.
name: table2-heldout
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
variants:
  paper: {control.tolerance_mm: 1, control.spacing_mm: 0.5}   # section IV: 1 mm tolerance, 0.5 mm spacing
  shipped: {}                                                   # the scenario files as they are
