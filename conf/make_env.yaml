# Primary config behind sparsevis.envs.make_env(): the environment alone, on its defaults.
defaults:
  - env: paper
  - _self_
