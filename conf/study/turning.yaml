# Turning test (Sec. III, Fig. 6(d)): flat ground, psi_ref kept 0.3 rad ahead of psi.
# python -m sparsevis.evaluate study=turning checkpoint=PATH
defaults: [study_schema, _self_]   # the schema: sparsevis/schema/
title: "Turning while walking on flat ground, |psi_ref - psi| = 0.3 rad"
layout: turning
scenarios:
  - turning_vx03
  - turning_vx05
reference: null
