# Table II, row A: the letter A with the white cuboid (paper, figure 4).
# Settings beyond the paper (docs/scenarios.md): identification moves held 0.3 s before the POM is
# sampled; the grip guard; a 0.15 mm tolerance (the paper's 1 mm: --set control.tolerance_mm=1
# --set control.spacing_mm=0.5); the shape centred on the start.
name: icra-A
object: urdf/objects/white_cuboid.urdf
pom: {tag_id: 3, tag_size_mm: 20}
prior: data/model_o_prior.json
filter: {estimator: particle, particles: 10000, explore_rad: 0.03, min_move_ratio: 1.4, settle_s: 0.3, sigma: 0.003, epsilon: 0.25, max_iterations: 30}
control: {tolerance_mm: 0.15, spacing_mm: 0.05, max_steps_per_waypoint: 50, grip_floor_nm: 0.2}
grasp: {holding_tension_n: 50}
realism: {pixel_noise: 2.0, servo_ticks_per_rev: 4096, deadband_ticks: 1}
path: {kind: text, text: "A", height_mm: 10, anchor: centre}
