# The paper's "Uniform" baseline (Sec. III-A, Fig. 5): one stage, all final-stage tasks
# sampled uniformly from scratch, run for stages.uniform.max_frames (it does not end on
# policy noise).  Set the budget to the curriculum's total frames:
#   curriculum=uniform curriculum.stages.uniform.max_frames=<frames>
defaults:
  - curriculum_schema
  - /curriculum/stage@stages.uniform: uniform
  - _self_

order: [uniform]
min_policy_noise: 0.2
noise_tol: 1.0e-5
start: null
stop_after: null
