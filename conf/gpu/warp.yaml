# @package _global_
# Training on one GPU (issue 17; docs/warp.md): the Warp backend's 4,096 worlds on cuda with the
# large-batch PPO of conf/algo/ppo_gpu.yaml, in one process (the learner on the same GPU).
#   python -m sparsevis.train +gpu=warp [device=cuda:1] [env.num_envs=8192 ...]
defaults:
  - override /algo: ppo_gpu
env:
  backend: warp
  num_envs: 4096
device: cuda
collector:
  workers: 1
