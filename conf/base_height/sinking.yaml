# @package env
# A cost on a sinking base (not the paper's; sparsevis/envs/rewards.py: base_height_reward):
# c (h - 0.45 m)^2 per step while the base is lower than 0.45 m above the mean ground under
# its hips, 0 above it. With c = -20 a base 10 cm low costs 0.2 per step, a fifth of what
# tracking the command at best earns (r_v <= 1); 5 cm costs 0.05.
#   python -m sparsevis.train +base_height=sinking ...
reward:
  c_base_height: -20.0
  base_height_target: 0.45
