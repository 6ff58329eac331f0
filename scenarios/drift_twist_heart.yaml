# Drift: the small heart with the blue prism, twisted in the grasp 6 s along the path (0.01 N m about the palm normal for 0.2 s).
# The controller sees the event only through the camera and the servos (issue 19's drift scenarios).
# Its base row: scenarios/heart_small.yaml, whose settings are repeated here unchanged.
name: drift-twist-heart
object: urdf/objects/blue_prism.urdf
pom: {tag_id: 4, tag_size_mm: 20}
prior: data/model_o_prior.json
filter: {estimator: particle, particles: 10000, explore_rad: 0.03, min_move_ratio: 1.4, settle_s: 0.3, sigma: 0.003, epsilon: 0.25, max_iterations: 30}
control: {tolerance_mm: 0.15, spacing_mm: 0.05, max_steps_per_waypoint: 50, grip_floor_nm: 0.2}
grasp: {holding_tension_n: 50}
realism: {pixel_noise: 2.0, servo_ticks_per_rev: 4096, deadband_ticks: 1}
path: {kind: heart, width_mm: 5.4, height_mm: 5.2, anchor: centre}
events:
  - {at_s: 6, kind: push, torque_nm: [0, 0, 0.01], duration_s: 0.2}
