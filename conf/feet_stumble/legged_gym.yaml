# @package env
# legged_gym's stumble cost (not the paper's; sparsevis/envs/rewards.py: feet_stumble_reward):
# -1 on each control step on which a foot touches the terrain through a mostly horizontal
# contact (normal |n_xy| > 5 |n_z|, legged_gym tests the force), a toe against a riser face;
# per step it weighs what tracking the command at best earns (r_v <= 1). A candidate of the
# stairs campaign (docs/stairs_campaign.md), not adopted (docs/decisions.md): the gait study
# found fore feet stubbing 15-19% and hind feet 19-46% of the 17-20 cm riser edges they pass.
#   python -m sparsevis.train +experiment=stairs +feet_stumble=legged_gym ...
reward:
  c_feet_stumble: -1.0
