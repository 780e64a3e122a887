# Sensor faults beyond Table IV (not the paper's): the paper's stairs and flat ground at 0.6 /
# 0.5 m/s with each fault of sparsevis.transforms at three levels (mild, moderate, severe):
#   dropout  no echo (the ray reads 8 m) per ray and step, p = 0.05 / 0.2 / 0.5
#   spikes   a spurious return uniform in 0.1-8 m per ray and step, p = 0.01 / 0.05 / 0.2
#   stuck    a ray frozen at its first reading, per episode, p = 0.1 / 0.3 / 0.6
#   bias     a per-episode offset per ray, std = 0.02 / 0.05 / 0.1 m
#   scale    a per-episode gain 1 + N(0, std) per ray, std = 0.02 / 0.05 / 0.1
#   latency  readings 1 / 3 / 10 control steps late (10 / 30 / 100 ms at 100 Hz)
#   python -m sparsevis.evaluate study=robustness checkpoint=anymal_b_delta
defaults: [study_schema, _self_]   # the schema: sparsevis/schema/
title: "Sensor faults: success on the paper's stairs (vx = 0.6) and flat ground (vx = 0.5)"
layout: table3
scenarios:
  - stairs_v06
  - flat_vx05
grid:
  sensor_faults:
    - {dropout: {p: 0.05}}
    - {dropout: {p: 0.2}}
    - {dropout: {p: 0.5}}
    - {spikes: {p: 0.01}}
    - {spikes: {p: 0.05}}
    - {spikes: {p: 0.2}}
    - {stuck: {p: 0.1}}
    - {stuck: {p: 0.3}}
    - {stuck: {p: 0.6}}
    - {bias: {std: 0.02}}
    - {bias: {std: 0.05}}
    - {bias: {std: 0.1}}
    - {scale: {std: 0.02}}
    - {scale: {std: 0.05}}
    - {scale: {std: 0.1}}
    - {latency: {steps: 1}}
    - {latency: {steps: 3}}
    - {latency: {steps: 10}}
include_base: true
