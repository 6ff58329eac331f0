# An estimator setting over a grid: the particle count of the default filter on the small heart
# and the C, seeds 1 to 5 (not the held-out 101-110, since this is a sweep to choose a setting on).
# `ijpf sweep sweeps/particles_grid.yaml --jobs 2`, then runs/particles-grid/report.md.
name: particles-grid
scenarios: [../scenarios/heart_small.yaml, ../scenarios/icra_c.yaml]
seeds: 1-5
grid:
  filter.particles: [1000, 3000, 10000]
