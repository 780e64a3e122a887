# @package env.terrain_levels
# Terrain levels with legged_gym's rules (sparsevis/envs/terrain_levels.py; not the paper's,
# whose steps and risers are 10-20 cm from the first obstacle stage on): stair risers and
# step heights from 2 to 20 cm in 10 levels of 1.8 cm; start levels uniform in 0..5
# (legged_gym's max_init_terrain_level = 5 of num_rows = 10).
#   python -m sparsevis.train +terrain_levels=legged_gym ...
rule: legged_gym
n_levels: 10
max_init_level: 5
promote_fraction: 0.5    # promote past this fraction of the course (legged_gym's); 1.0: past its end
revisit_fraction: 0.0    # the share of episodes at a random lower level, moving no level (not legged_gym's)
params:
  stairs: {riser: [0.02, 0.20]}
  step: {height: [0.02, 0.20]}
