# Table II, row I: the letter I with the yellow cylinder (paper, figure 4).
name: icra-I
object: urdf/objects/yellow_cylinder.urdf
pom: {tag_id: 0, tag_size_mm: 20}
prior: data/model_o_prior.json
filter: {estimator: particle, particles: 10000, explore_rad: 0.02, sigma: 0.003, epsilon: 0.25, max_iterations: 30}
control: {tolerance_mm: 1.0, max_steps_per_waypoint: 50, spacing_mm: 0.5}
realism: {pixel_noise: 2.0, servo_ticks_per_rev: 4096, deadband_ticks: 1}
path: {kind: text, text: "I", height_mm: 10}
