# The paper's "Uniform" baseline (Sec. III-A, Fig. 5): trained from scratch with every task of
# the final stage sampled uniformly, i.e. p(T) uniform over the four training terrains with
# stage delta's command ranges.  It does not end on policy noise: the paper stopped it "after
# the same number of steps in which our curriculum reaches our stop condition on policy noise".
# max_frames is therefore a budget to set to the curriculum's total frame count (the last
# StageRecord.total_frames of a curriculum run), e.g.
#   curriculum.stages.uniform.max_frames=<frames>
# The default is the paper's own total: 11.2 months of simulated time across all
# environments at the 100 Hz control rate, 11.2 * 30.4375 d * 86400 s * 100 ~= 2.945e9 frames.
name: uniform
end_on_noise: false
max_frames: 2945000000
terrain_probs:
  flat: 0.25
  step: 0.25
  ramp: 0.25
  stairs: 0.25
commands:
  flat:   {vx: [-0.7, 0.7], vy: [-0.3, 0.3], zero_below: 0.15}
  step:   {vx: [0.15, 0.7], vy: [0.0, 0.0],  zero_below: 0.0}
  ramp:   {vx: [0.15, 0.7], vy: [0.0, 0.0],  zero_below: 0.0}
  stairs: {vx: [0.15, 0.7], vy: [0.0, 0.0],  zero_below: 0.0}
