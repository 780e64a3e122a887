# @package env
# legged_gym's stumble cost (not the paper's; sparsevis/envs/rewards.py: feet_stumble_reward):
# -1 on each control step on which a foot's terrain contact force is mostly horizontal
# (|F_xy| > 5 |F_z|), i.e. a toe pushing into a riser face instead of stepping on the tread;
# per step it weighs what tracking the command at best earns (r_v <= 1). A candidate of the
# stairs campaign (docs/stairs_campaign.md): the gait study found fore feet stubbing 15-19%
# and hind feet 19-46% of the 17-20 cm riser edges they pass.
#   python -m sparsevis.train +experiment=stairs +feet_stumble=legged_gym ...
reward:
  c_feet_stumble: -1.0
