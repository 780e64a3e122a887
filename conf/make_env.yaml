# Primary config behind sparsevis.envs.make_env(): the environment alone, on its defaults.
defaults:
  - make_env_schema
  - env: paper
  - _self_
