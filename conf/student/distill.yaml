# @package _global_
# Teacher-student distillation (not the paper's; sparsevis/training/distill.py): the 11-ray
# policy collects with its own actions and learns the mean actions of a frozen teacher
# (+teacher=privileged) on what it visits, instead of PPO's objective; rsl_rl's Distillation
# defaults (learning rate 1e-3, fixed; MSE). The env emits the privileged features for the
# teacher; the student and its critic do not read them.
#   python -m sparsevis.train +experiment=stairs +student=distill distill_from=<teacher run>/checkpoints/last.pt \
#       init_from=<line>/checkpoints/last.pt ...
distill_from: ???
env:
  privileged_obs: true
algo:
  lr: 0.001
  desired_kl: null
