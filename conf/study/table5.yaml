# Table V (tab:success_unseen): unseen terrains at vx = 0.6 with sigma_n = 0.03 m.
# python -m sparsevis.evaluate study=table5 checkpoint=PATH
defaults: [study_schema, _self_]   # the schema: sparsevis/schema/
title: "Table V. Success rates on terrains not seen in training, exteroceptive noise sigma_n = 3 cm"
layout: table5
scenarios:
  - barriers_v06_noise003
  - ditches_v06_noise003
  - alt_stairs_full_v06_noise003
  - alt_stairs_first_v06_noise003
reference: null
