# python -m sparsevis.demo: a short look at a policy on each kind of seen terrain
# (Table III rows; the demo runs 5 repetitions of each and films backward walking and stairs).
title: "Demo: a policy on flat ground (forward, backward), a ramp and stairs (Table III rows)"
layout: table3
scenarios:
  - flat_vx05
  - flat_vxm05
  - ramp_v06
  - stairs_v06
reference: null
