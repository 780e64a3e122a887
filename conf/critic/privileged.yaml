# @package _global_
# An asymmetric critic (not the paper's; issue 13's A/B candidate): the value function also
# reads the env's privileged terrain features (sparsevis/envs/privileged.py: heights along
# the heading, foot clearances, the obstacle height); the policy still reads only the
# proprioception and the 11 rays, so a trained policy runs on the paper's sensors alone.
# From a policy trained without it (init_from=...), the critic starts with zero weights on
# the new inputs: exactly the old value function.
#   python -m sparsevis.train +critic=privileged ...
env:
  privileged_obs: true
policy:
  critic_obs_keys: [proprio, rays, privileged]
