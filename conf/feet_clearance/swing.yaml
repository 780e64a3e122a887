# @package env
# A cost on feet that travel low (not the paper's; sparsevis/envs/rewards.py:
# feet_clearance_reward): c sum_i max(target - z_i, 0) tanh(2 v_i), z_i a foot's lowest point
# above the terrain under it, v_i its horizontal speed; a foot at rest pays nothing. A
# candidate of the stairs campaign (docs/stairs_campaign.md): the gait study found the hind
# feet clearing riser edges by 1-3 cm and stubbing 20-50% of them. -0.5 charges the shipped
# policy ~0.11 per control step on flat ground and on stairs (its torque term: ~0.13).
#   python -m sparsevis.train +experiment=stairs +feet_clearance=swing ...
reward:
  c_feet_clearance: -0.5
  feet_clearance_target: 0.1
