# python -m sparsevis.demo: a short look at a policy on each kind of seen terrain
# (Table III rows, and stairs with 2-5 cm risers, which the shipped policy climbs: the paper's
# are 10-20 cm). The demo runs 5 repetitions of each and films backward walking and the low stairs.
defaults: [study_schema, _self_]   # the schema: sparsevis/schema/
title: "Demo: a policy on flat ground (forward, backward), a ramp and stairs (Table III rows; low stairs)"
layout: table3
scenarios:
  - flat_vx05
  - flat_vxm05
  - ramp_v06
  - stairs_v06
  - stairs_low_v06
reference: null
