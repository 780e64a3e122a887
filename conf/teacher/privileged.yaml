# @package _global_
# A teacher for teacher-student training (not the paper's; Lee et al. 2020, Miki et al. 2022):
# the actor and the critic also read the env's privileged terrain features
# (sparsevis/envs/privileged.py: heights along the heading from 0.6 m behind the base, under
# the hind legs the rays never see, to 1.2 m ahead; foot clearances; the obstacle height).
# A teacher does not run on the paper's sensors (export refuses it); an 11-ray student is
# distilled from it. From a policy trained without it (init_from=...), both networks start
# with zero weights on the new inputs: exactly the old policy and value function.
#   python -m sparsevis.train +experiment=stairs +teacher=privileged init_from=<line>/checkpoints/last.pt ...
env:
  privileged_obs: true
policy:
  actor_extra_keys: [privileged]
  critic_obs_keys: [proprio, rays, privileged]
