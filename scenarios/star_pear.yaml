# Table II, row Star: a star with the yellow pear, its POM (the tag) 17 mm off the pear's centre (paper, figure 5c). Size not given: 10 mm across its tips.
# Settings beyond the paper (docs/scenarios.md): identification moves held 0.3 s before the POM is
# sampled; the grip guard; a 0.15 mm tolerance (the paper's 1 mm: --set control.tolerance_mm=1
# --set control.spacing_mm=0.5); the shape centred on the start; the grasp drawn per seed
# (realism.*). Grasp closed to 45 N, not the other rows' 50: with the grasp varied, the pear slipped
# out on 2 of tuning seeds 11-20 at 50 N, 4 at 55 N, 8 at 60 N, none of seeds 1-20 at 45 N (seeds
# 101-110 are held out and were not used). The grip guard's ceiling at 0.84 N m (80 N of tendon):
# where the pear jams short of a goal, equation 10 winds one tendon on (to 88-100 N) until the pear
# slips out; with the ceiling it lets that tendon out instead. Shipped settings, tuning seeds 1-100:
# 89 of 100 completed without it, 99 with it. 10 of the 11 that slipped had passed 80 N, against 5
# of the 89 that completed (median highest tension 73 N); no other row's tendon passed 63 N on
# training seeds (BENCHMARKS.md).
name: star-pear
object: urdf/objects/yellow_pear.urdf
pom: {tag_id: 5, tag_size_mm: 15}
prior: data/model_o_prior.json
filter: {estimator: particle, particles: 10000, explore_rad: 0.03, min_move_ratio: 1.4, settle_s: 0.3, sigma: 0.003, epsilon: 0.25, max_iterations: 30}
control: {tolerance_mm: 0.15, spacing_mm: 0.05, max_steps_per_waypoint: 50, grip_floor_nm: 0.2, grip_ceiling_nm: 0.84}
grasp: {holding_tension_n: 45}
realism: {pixel_noise: 2.0, servo_ticks_per_rev: 4096, deadband_ticks: 1}
path: {kind: star, size_mm: 10, tips: 5, anchor: centre}
