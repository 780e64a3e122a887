# Stage beta (paper Sec. II-C-3): as alpha, except that flat floor tasks add a lateral
# reference velocity vy ~ U[-0.3, 0] m/s (reference yaw still zero).
# Sign convention: the paper calls this range "lateral left components"; in this library's
# TaskDraw convention vy > 0 is to the LEFT, so [-0.3, 0] is a rightward component here.  The
# paper's numbers are kept as published; stage delta makes the range symmetric ([-0.3, 0.3]),
# so the final policy sees both sides either way.
name: beta
end_on_noise: true
max_frames: null
terrain_probs:
  flat: 0.3
  step: 0.1
  ramp: 0.1
  stairs: 0.5
commands:
  flat:   {vx: [0.0, 0.7],  vy: [-0.3, 0.0], zero_below: 0.15}
  step:   {vx: [0.15, 0.7], vy: [0.0, 0.0],  zero_below: 0.0}
  ramp:   {vx: [0.15, 0.7], vy: [0.0, 0.0],  zero_below: 0.0}
  stairs: {vx: [0.15, 0.7], vy: [0.0, 0.0],  zero_below: 0.0}
