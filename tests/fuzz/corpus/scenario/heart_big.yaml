# Table II, row Big Heart: 12.1 x 12.4 mm with the blue prism (paper, figure 5b).
# Settings beyond the paper (docs/scenarios.md): identification moves held 0.3 s before the POM is
# sampled; the grip guard; a 0.15 mm tolerance (the paper's 1 mm: --set control.tolerance_mm=1
# --set control.spacing_mm=0.5); the shape centred on the start; the grasp drawn per seed
# (realism.*). Grasp closed to 60 N, not the other rows' 50: with the grasp varied, at 50 N the
# prism popped out near the heart's lower tip on 4 of tuning seeds 11-20 (placed yawed by -4 to -5
# degrees), at 60 N on 1 of 20 (seeds 1-20; seeds 101-110 are held out and were not used).
name: heart-big
object: urdf/objects/blue_prism.urdf
pom: {tag_id: 4, tag_size_mm: 20}
prior: data/model_o_prior.json
filter: {estimator: particle, particles: 10000, explore_rad: 0.03, min_move_ratio: 1.4, settle_s: 0.3, sigma: 0.003, epsilon: 0.25, max_iterations: 30}
control: {tolerance_mm: 0.15, spacing_mm: 0.05, max_steps_per_waypoint: 50, grip_floor_nm: 0.2}
grasp: {holding_tension_n: 60}
realism: {pixel_noise: 2.0, servo_ticks_per_rev: 4096, deadband_ticks: 1}
path: {kind: heart, width_mm: 12.1, height_mm: 12.4, anchor: centre}
