# Table III (tab:success_rates): seen terrains, 60 repetitions per task, noiseless sensor.
# python -m sparsevis.evaluate study=table3 checkpoint=PATH
defaults: [study_schema, _self_]   # the schema: sparsevis/schema/
title: "Table III. Performance over seen terrains (success rate; MSE, mean ± std of the error terms)"
layout: table3
scenarios:
  - stairs_v08
  - stairs_v06
  - stairs_v04
  - ramp_v08
  - ramp_v06
  - ramp_v04
  - step_v08
  - step_v06
  - step_v04
  - flat_vx07
  - flat_vxm07
  - flat_vx05
  - flat_vxm05
  - flat_vy03
  - flat_vym03
  - flat_vx03_vy03
  - flat_vxm05_vym03
reference: null
figures:
  # Fig. 7: body velocities and height on stairs at three forward commands.
  - {kind: velocities, name: fig7_stairs_velocities, scenarios: [stairs_v04, stairs_v06, stairs_v08]}
  # Fig. 8: fore-leg hip/knee flexion while climbing stairs.
  - {kind: joints, name: fig8_stairs_joints, scenarios: [stairs_v06]}
