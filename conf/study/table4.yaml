# Table IV (tab:success_rates_noise): stairs at vx = 0.6 with Gaussian ray noise; error
# statistics as ratios to the noiseless stairs_v06 row (run again here, same seeds).
# python -m sparsevis.evaluate study=table4 checkpoint=PATH
defaults: [study_schema, _self_]   # the schema: sparsevis/schema/
title: "Table IV. Stairs, vx = 0.6, vy = 0, with exteroceptive noise (ratios to the noiseless row)"
layout: table4
scenarios:
  - stairs_v06
grid:                    # rows stairs_v06_noise001 ... stairs_v06_noise015 (sigma_n in m)
  noise_std: [0.01, 0.03, 0.07, 0.11, 0.15]
include_base: false
reference: stairs_v06
figures:
  - {kind: velocities, name: stairs_noise_velocities, scenarios: [stairs_v06, stairs_v06_noise007, stairs_v06_noise015]}
