# @package _global_
# The stairs campaign's adopted recipe (not the paper's; each piece adopted by an A/B at equal
# frames, docs/decisions.md and results/REPORT.md, 2026-12-17 to 21): stage delta
# from the shipped policy; legged_gym's terrain levels on stair risers and step heights of
# 2-20 cm, a level up only past the course's end, a fifth of the episodes at a lower level;
# 14 s episodes from 0.5-1 m before the course, so that a robot can reach the goal; entropy
# 0.001 and rsl_rl's adaptive learning rate.
#   python -m sparsevis.train +experiment=stairs max_hours=2.5
defaults:
  - /terrain_levels: legged_gym
  - _self_

stage: delta
init_from: anymal_b_delta
snapshot_every: 50
algo:
  entropy_coeff: 0.001
  desired_kl: 0.01
env:
  episode_length_s: 14.0
  terrain:
    start_x: [0.5, 1.0]
  terrain_levels:
    promote_fraction: 1.0
    revisit_fraction: 0.2
