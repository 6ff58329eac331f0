# Table II, row C: the letter C with the blue oval (paper, figure 4).
name: icra-C
object: urdf/objects/blue_oval.urdf
pom: {tag_id: 1, tag_size_mm: 20}
prior: data/model_o_prior.json
filter: {estimator: particle, particles: 10000, explore_rad: 0.02, sigma: 0.003, epsilon: 0.25, max_iterations: 30}
control: {tolerance_mm: 1.0, max_steps_per_waypoint: 50, spacing_mm: 0.5}
realism: {pixel_noise: 2.0, servo_ticks_per_rev: 4096, deadband_ticks: 1}
path: {kind: text, text: "C", height_mm: 10}
