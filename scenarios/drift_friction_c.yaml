# Drift: the C with the blue oval, its pad friction dropping to 0.8 of the trial's 3 s along the path.
# Chosen on training seeds 1 to 5 (BENCHMARKS.md): at 0.55 the oval fell out on four of them, at 0.65 and 0.7 on one, at 0.8 on none.
# The controller sees the event only through the camera and the servos (issue 19's drift scenarios).
# Its base row: scenarios/icra_c.yaml, whose settings are repeated here unchanged.
name: drift-friction-c
object: urdf/objects/blue_oval.urdf
pom: {tag_id: 1, tag_size_mm: 20}
prior: data/model_o_prior.json
filter: {estimator: particle, particles: 10000, explore_rad: 0.03, min_move_ratio: 1.4, settle_s: 0.3, sigma: 0.003, epsilon: 0.25, max_iterations: 30}
control: {tolerance_mm: 0.15, spacing_mm: 0.05, max_steps_per_waypoint: 50, grip_floor_nm: 0.2}
grasp: {holding_tension_n: 50}
realism: {pixel_noise: 2.0, servo_ticks_per_rev: 4096, deadband_ticks: 1}
path: {kind: text, text: "C", height_mm: 10, anchor: centre}
events:
  - {at_s: 3, kind: friction, friction_scale: 0.8}
