# @package env
# A cost on sinking hips (not the paper's; sparsevis/envs/rewards.py: hip_height_reward):
# c sum_i (h_i - 0.45 m)^2 over the hips lower than 0.45 m above the ground under each of them,
# 0 above it. Where +base_height=sinking watches the base above the mean ground under the hips,
# this asks each hip to rise with its own ground: the fore hips over a tread, the body pitched
# up along the stairs. With c = -20 one hip 10 cm low costs 0.2 per step, as sinking's base does.
#   python -m sparsevis.train +base_height=hips ...
reward:
  c_hip_height: -20.0
  hip_height_target: 0.45
