# python -m sparsevis.evaluate policy=scripted [policy.gait=trot]: a non-learned controller
# (sparsevis/evaluation/scripted.py) on conf/env and conf/transforms; no checkpoint needed.
defaults: [scripted_schema, _self_]   # the schema: sparsevis/schema/
kind: scripted
gait: stand              # stand (nominal pose) | trot (open-loop diagonal trot)
frequency: 2.5           # Hz, trot
hip_amplitude: 0.1       # rad, trot HFE swing (forward in swing); stable with the paper's PD gains
knee_amplitude: 0.3      # rad, trot KFE flexion in swing
