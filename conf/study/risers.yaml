# Riser-height sweep (not in the paper, whose stairs draw risers from 10-20 cm): stairs at
# vx = 0.6 m/s with the riser drawn in 3 cm bands from 2 to 20 cm (tread 30 cm), to see how
# high a policy climbs.  60 repetitions per band; a quick look:
#   python -m sparsevis.evaluate study=risers checkpoint=PATH repetitions=20
defaults: [study_schema, _self_]   # the schema: sparsevis/schema/
title: "Stairs, vx = 0.6, vy = 0: success per riser height band [m]"
layout: table3
scenarios:
  - stairs_v06
grid:
  terrain_params:
    - {riser: [0.02, 0.05]}
    - {riser: [0.05, 0.08]}
    - {riser: [0.08, 0.11]}
    - {riser: [0.11, 0.14]}
    - {riser: [0.14, 0.17]}
    - {riser: [0.17, 0.20]}
include_base: false
