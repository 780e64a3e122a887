# Physical changes beyond the paper (env.randomize; not the paper's): the paper's stairs and
# flat ground at 0.6 / 0.5 m/s with each change at three levels (mild, moderate, severe),
# fixed for the whole evaluation (a range [x, x]):
#   friction_scale  the feet's and the terrain's sliding friction x 0.7 / 0.5 / 0.3
#   payload_kg      5 / 10 / 20 kg on the base (ANYmal B: about 30 kg)
#   motor_strength  every joint's torque (gains and limit) x 0.9 / 0.75 / 0.6
#   ray_pitch_deg   the ray fan's mount pitched 3 / 6 / 10 degrees further down
#   push_velocity   every 2 s the base's planar velocity set uniform in [-v, v]^2, v = 0.3 / 0.6 / 1 m/s
#   python -m sparsevis.evaluate study=dynamics checkpoint=anymal_b_delta
#   python -m sparsevis.evaluation.fault_curves <its out=>     # success against level
defaults: [study_schema, _self_]   # the schema: sparsevis/schema/
title: "Physical changes: success on the paper's stairs (vx = 0.6) and flat ground (vx = 0.5)"
layout: table3
scenarios:
  - stairs_v06
  - flat_vx05
grid:
  dynamics:
    - {friction_scale: [0.7, 0.7]}
    - {friction_scale: [0.5, 0.5]}
    - {friction_scale: [0.3, 0.3]}
    - {payload_kg: [5.0, 5.0]}
    - {payload_kg: [10.0, 10.0]}
    - {payload_kg: [20.0, 20.0]}
    - {motor_strength: [0.9, 0.9]}
    - {motor_strength: [0.75, 0.75]}
    - {motor_strength: [0.6, 0.6]}
    - {ray_pitch_deg: [3.0, 3.0]}
    - {ray_pitch_deg: [6.0, 6.0]}
    - {ray_pitch_deg: [10.0, 10.0]}
    - {push_interval_s: 2.0, push_velocity: 0.3}
    - {push_interval_s: 2.0, push_velocity: 0.6}
    - {push_interval_s: 2.0, push_velocity: 1.0}
include_base: true
