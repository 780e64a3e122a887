# @package _global_
# Sweeps on a SLURM cluster (hydra-submitit-launcher): one SLURM job per run, e.g.
#   python -m sparsevis.train -m hydra/launcher=slurm hydra.launcher.partition=cpu seed=0,1,2
# Each job's collector.workers=auto takes the cores SLURM gives it (cpus_per_task).
defaults:
  - /hydra/launcher/submitit_slurm@hydra.launcher  # the plugin's schema, extended below
  - _self_
hydra:
  launcher:
    partition: null          # the cluster's partition (hydra.launcher.partition=...)
    timeout_min: 720         # a training stage on 8 cores takes hours
    cpus_per_task: 8
    mem_gb: 16
    nodes: 1
    tasks_per_node: 1
    array_parallelism: 64
