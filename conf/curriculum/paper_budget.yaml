# The paper's curriculum with a frame budget per stage, sized for a small machine.
# A stage ends when the policy noise reaches min_policy_noise (as in the paper) or when its
# budget is spent, whichever comes first.  Why: on 2 CPU cores (about 22x real time) the
# warm-up's noise fell from 1.0 to 0.59 in 7.7M frames and was then falling by only about
# 0.01 per million frames (results/training/warmup_seed0_run/train_log.csv), so reaching 0.2
# would take an estimated 40M+ frames, or more than 5 h for the warm-up alone.  The paper
# spent 3.7/5.2/5.3/6.3/6.5 h per stage at 300x real time.
# Budgets here sum to 15M frames (about 2 h at 2,200 frames/s); scale them with e.g.
#   curriculum.stages.alpha.max_frames=20000000
# Start from the shipped warm-up policy:
#   python -m sparsevis.train curriculum=paper_budget curriculum.start=alpha \
#       init_from=policies/anymal_b_warmup/policy.pt
defaults:
  - paper
  - _self_

stages:
  warmup: {max_frames: 8000000}
  alpha: {max_frames: 5000000}
  beta: {max_frames: 2500000}
  gamma: {max_frames: 4500000}
  delta: {max_frames: 3000000}
