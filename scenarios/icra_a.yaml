# Table II, row A: the letter A with the white cuboid (paper, figure 4).
name: icra-A
object: urdf/objects/white_cuboid.urdf
pom: {tag_id: 3, tag_size_mm: 20}
prior: data/model_o_prior.json
filter: {estimator: particle, particles: 10000, explore_rad: 0.02, sigma: 0.003, epsilon: 0.25, max_iterations: 30}
control: {tolerance_mm: 1.0, max_steps_per_waypoint: 50, spacing_mm: 0.5}
realism: {pixel_noise: 2.0, servo_ticks_per_rev: 4096, deadband_ticks: 1}
path: {kind: text, text: "A", height_mm: 10}
