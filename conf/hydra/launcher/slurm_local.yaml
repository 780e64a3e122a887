# @package _global_
# The submitit launcher with submitit's local executor: jobs run as processes of this machine
# (how the slurm launcher is tested without a cluster), e.g.
#   python -m sparsevis.evaluate -m hydra/launcher=slurm_local policy=scripted scenario=flat_vx05 seed=0,1
defaults:
  - /hydra/launcher/submitit_local@hydra.launcher  # the plugin's schema, extended below
  - _self_
hydra:
  launcher:
    timeout_min: 60
    cpus_per_task: 1
    nodes: 1
    tasks_per_node: 1
