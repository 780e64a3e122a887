# Warm-up stage (paper Sec. II-C-3): flat floor only; forward reference velocity uniform in
# [0, 0.7] m/s with every value below 0.15 m/s clipped to zero (so standing still has
# probability 0.15/0.7); lateral reference velocity and reference yaw are zero.
# Velocities are in the body/heading frame, m/s; vy > 0 is to the left (TaskDraw convention).
name: warmup
end_on_noise: true     # ends when the policy noise reaches curriculum.min_policy_noise
max_frames: null       # no frame budget
terrain_probs:
  flat: 1.0
commands:
  flat: {vx: [0.0, 0.7], vy: [0.0, 0.0], zero_below: 0.15}
