# python -m sparsevis.evaluate policy=scripted [policy.gait=trot]: a non-learned controller
# (sparsevis/evaluation/scripted.py) on conf/env and conf/transforms; no checkpoint needed.
kind: scripted
gait: stand              # stand (nominal pose) | trot (open-loop diagonal trot)
frequency: 2.5           # Hz, trot
hip_amplitude: 0.15      # rad, trot HFE swing (forward in swing)
knee_amplitude: 0.4      # rad, trot KFE flexion in swing
