# @package _global_
# A ray history (not the paper's, whose policy is memoryless, Sec. III-C): the actor and the
# critic also read the readings of the last 0.1-1 s (10 readings, 10 control steps apart;
# sparsevis.transforms.RayHistory), the terrain the fan passed over, now under the legs (the
# hind thighs catch the stair edges at 14-20 cm, issue 27). From a policy trained without it
# (init_from=, fork_from=), both networks start with zero weights on the new inputs: exactly
# the old policy and value function.
#   python -m sparsevis.train +experiment=stairs +history=rays init_from=null fork_from=<line> run_dir=runs/history
transforms:
  history: {frames: 10, stride: 10}
policy:
  actor_extra_keys: [ray_history]
  critic_obs_keys: [proprio, rays, ray_history]
