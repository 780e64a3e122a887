# @package env.randomize
# legged_gym's domain randomisation (not the paper's; legged_robot_config.py, domain_rand):
# friction 0.5-1.25, a base mass +-1 kg, pushes setting the base's planar velocity up to
# 1 m/s every 15 s. legged_gym draws friction per robot once; here every episode draws its
# own. Motor strength and the ray mount's pitch are not legged_gym's: set them by key
# (env.randomize.motor_strength=[0.9,1.1], env.randomize.ray_pitch_deg=[-3,3]).
#   python -m sparsevis.train +randomize=legged_gym ...
friction_scale: [0.5, 1.25]
payload_kg: [-1.0, 1.0]
push_interval_s: 15.0
push_velocity: 1.0
