# Stage alpha (paper Sec. II-C-3): step, ramp and stairs enter p(T) with 0.1, 0.1, 0.5, flat
# floor keeps 0.3.  On step/ramp/stairs vx ~ U[0.15, 0.7] m/s (forward only, vy = 0); flat
# floor tasks are sampled as in the warm-up.
# Probabilities must sum to 1: override two at a time, e.g.
#   curriculum.stages.alpha.terrain_probs.stairs=0.4 curriculum.stages.alpha.terrain_probs.flat=0.4
name: alpha
end_on_noise: true
max_frames: null
terrain_probs:
  flat: 0.3
  step: 0.1
  ramp: 0.1
  stairs: 0.5
commands:
  flat:   {vx: [0.0, 0.7],  vy: [0.0, 0.0], zero_below: 0.15}
  step:   {vx: [0.15, 0.7], vy: [0.0, 0.0], zero_below: 0.0}
  ramp:   {vx: [0.15, 0.7], vy: [0.0, 0.0], zero_below: 0.0}
  stairs: {vx: [0.15, 0.7], vy: [0.0, 0.0], zero_below: 0.0}
