# @package env
# legged_gym's swing reward (not the paper's; legged_robot_config.py: feet_air_time = 1.0,
# threshold 0.5 s, commands above 0.1 m/s; _reward_feet_air_time): at each touchdown a foot
# earns its air time minus 0.5 s, so long swings pay and short shuffles cost.  Scale 2: the
# term is per touchdown, and our control runs at 100 Hz against legged_gym's 50 Hz (see
# sparsevis/envs/rewards.py: feet_air_time_reward).
#   python -m sparsevis.train +feet_air_time=legged_gym ...
reward:
  c_feet_air_time: 2.0
  feet_air_time_threshold: 0.5
  feet_air_time_min_command: 0.1
