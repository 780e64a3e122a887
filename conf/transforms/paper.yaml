# The sensor model between the env and the policy (sparsevis.transforms.sensor_pipeline):
# clip to the 0.1-8 m range of commercial depth sensors, Gaussian noise (off in training,
# Table IV at evaluation), re-clip, ablation of 1-based ray numbers (Sec. III-C).
defaults: [transforms_schema, _self_]   # the schema: sparsevis/schema/
ray_key: rays
clip: {low: 0.1, high: 8.0}
noise: {std: 0.0, reclip: true, enabled: true}
ablation: {rays: [], mask: null, fill: null, p: 0.0, resample: episode}
# Sensor faults (not the paper's; each off at 0), in the chain's order: clip, scale, bias, noise,
# stuck, spikes, dropout, latency, ablation (sparsevis.transforms.sensor_pipeline).
scale: {std: 0.0}                        # RayScale: a per-episode gain 1 + N(0, std) per ray
bias: {std: 0.0}                         # RayBias: a per-episode offset N(0, std) m per ray
stuck: {p: 0.0}                          # RayStuck: a ray that keeps its first reading, per episode
spikes: {p: 0.0, low: 0.1, high: 8.0}   # RaySpikes: spurious returns uniform in [low, high], per step
dropout: {p: 0.0, fill: null}            # RayDropout: no echo, reads fill (null: clip.high), per step
latency: {steps: 0}                      # RayLatency: readings that arrive this many control steps late
# Not a fault: the readings of earlier control steps as an observation of their own, ray_history
# (RayHistory, after the ablation; 0 frames: none, the paper's memoryless policy; +history=rays).
history: {frames: 0, stride: 10}
