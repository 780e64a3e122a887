# Ablation study (Sec. III, perception-action reflex; Fig. 6(e)): every ray 1-11 ablated
# alone and rays 8-11 together (forced to 0.1 m, the minimum range), on every seen terrain
# at every Table III forward command, plus the unablated rows for comparison.
# 10 bases x 13 ray sets x 60 repetitions: a long run; restrict it with e.g.
#   python -m sparsevis.evaluate study=ablation checkpoint=PATH 'only=[stairs_v06,stairs_v06_ablate8-11]'
defaults: [study_schema, _self_]   # the schema: sparsevis/schema/
title: "Ablation of the exteroceptive rays: success rate per ablated ray set and task"
layout: ablation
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
grid:
  ablate: [[1], [2], [3], [4], [5], [6], [7], [8], [9], [10], [11], [8, 9, 10, 11]]
include_base: true
reference: null
