# Table II, row Small Heart: 5.4 x 5.2 mm with the blue prism (paper, figure 5a).
name: heart-small
object: urdf/objects/blue_prism.urdf
pom: {tag_id: 4, tag_size_mm: 20}
prior: data/model_o_prior.json
filter: {estimator: particle, particles: 10000, explore_rad: 0.02, sigma: 0.003, epsilon: 0.25, max_iterations: 30}
control: {tolerance_mm: 1.0, max_steps_per_waypoint: 50, spacing_mm: 0.5}
realism: {pixel_noise: 2.0, servo_ticks_per_rev: 4096, deadband_ticks: 1}
path: {kind: heart, width_mm: 5.4, height_mm: 5.2}
