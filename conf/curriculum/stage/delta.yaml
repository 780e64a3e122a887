# Stage delta (paper Sec. II-C-3), the final stage: as gamma, except that flat floor tasks
# sample the lateral velocity from [-0.3, 0.3] m/s (both sides).
name: delta
end_on_noise: true
max_frames: null
terrain_probs:
  flat: 0.3
  step: 0.1
  ramp: 0.1
  stairs: 0.5
commands:
  flat:   {vx: [-0.7, 0.7], vy: [-0.3, 0.3], zero_below: 0.15}
  step:   {vx: [0.15, 0.7], vy: [0.0, 0.0],  zero_below: 0.0}
  ramp:   {vx: [0.15, 0.7], vy: [0.0, 0.0],  zero_below: 0.0}
  stairs: {vx: [0.15, 0.7], vy: [0.0, 0.0],  zero_below: 0.0}
