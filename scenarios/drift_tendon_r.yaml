# Drift: the R with the red hexagon, the thumb's tendon creeping 0.3 mm on its spool 3 s along the path (its tension falls).
# The controller sees the event only through the camera and the servos (issue 19's drift scenarios).
# Its base row: scenarios/icra_r.yaml, whose settings are repeated here unchanged.
name: drift-tendon-r
object: urdf/objects/red_hexagon.urdf
pom: {tag_id: 2, tag_size_mm: 20}
prior: data/model_o_prior.json
filter: {estimator: particle, particles: 10000, explore_rad: 0.03, min_move_ratio: 1.4, settle_s: 0.3, sigma: 0.003, epsilon: 0.25, max_iterations: 30}
control: {tolerance_mm: 0.15, spacing_mm: 0.05, max_steps_per_waypoint: 50, grip_floor_nm: 0.2}
grasp: {holding_tension_n: 50}
realism: {pixel_noise: 2.0, servo_ticks_per_rev: 4096, deadband_ticks: 1}
path: {kind: text, text: "R", height_mm: 10, anchor: centre}
events:
  - {at_s: 3, kind: tendon, tendon: thumb, lengthen_mm: 0.3}
