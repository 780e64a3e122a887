# The paper's training curriculum (Sec. II-C-3): a warm-up stage and the four stages
# alpha..delta, trained in `order`.  Each stage ends when the policy noise (std of the action
# distribution averaged over action dimensions) reaches min_policy_noise; that policy is the
# stage's selected one and the next stage starts from it.
# Every stage is composed under stages.<name> and can be overridden from the command line:
#   curriculum.stages.alpha.commands.stairs.vx=[0.2,0.6]
#   curriculum.stages.alpha.terrain_probs.stairs=0.4 curriculum.stages.alpha.terrain_probs.flat=0.4
# Train part of it: curriculum.start=alpha (then beta..delta), or one stage alone:
#   curriculum.start=alpha curriculum.stop_after=alpha
defaults:
  - curriculum_schema
  - /curriculum/stage@stages.warmup: warmup
  - /curriculum/stage@stages.alpha: alpha
  - /curriculum/stage@stages.beta: beta
  - /curriculum/stage@stages.gamma: gamma
  - /curriculum/stage@stages.delta: delta
  - _self_

order: [warmup, alpha, beta, gamma, delta]
min_policy_noise: 0.2   # Table I; also the floor raisimGymTorch clamps the policy std at
noise_tol: 1.0e-5       # reaching the floor means noise <= min_policy_noise + noise_tol
start: null             # stage to start at (null: the first in order)
stop_after: null        # last stage to train (null: the last in order)
