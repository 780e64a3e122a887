# @package env
# legged_gym's contact choice (not the paper's; anymal_c_rough_config.py, which ANYmal B's
# config inherits): end the episode only on a terrain contact of the base
# (terminate_after_contacts_on = ["base"]) and cost each leg body that touches the terrain
# (penalize_contacts_on = ["SHANK", "THIGH"], reward scale collision = -1; see
# sparsevis/envs/rewards.py: collision_reward for the scale).  Our hips are added: legged_gym's
# ANYmal B URDF gives its HIP links no collision geometry, ours has (protector, heat fins),
# and the paper's fall test ends an episode on them.  The foot spheres on the shanks are
# never counted.  The height and tilt fall tests stay.
#   python -m sparsevis.train +contacts=legged_gym ...
termination:
  contact_bodies: [base]
reward:
  c_collision: -1.0
  collision_bodies: [LF_HIP, RF_HIP, LH_HIP, RH_HIP, LF_THIGH, RF_THIGH, LH_THIGH, RH_THIGH,
                     LF_SHANK, RF_SHANK, LH_SHANK, RH_SHANK]
