# The sensor model between the env and the policy (sparsevis.transforms.sensor_pipeline):
# clip to the 0.1-8 m range of commercial depth sensors, Gaussian noise (off in training,
# Table IV at evaluation), re-clip, ablation of 1-based ray numbers (Sec. III-C).
defaults: [transforms_schema, _self_]   # the schema: sparsevis/schema/
ray_key: rays
clip: {low: 0.1, high: 8.0}
noise: {std: 0.0, reclip: true, enabled: true}
ablation: {rays: [], mask: null, fill: null, p: 0.0, resample: episode}
spikes: {p: 0.0, low: 0.1, high: 8.0}   # RaySpikes: spurious returns uniform in [low, high] (not the paper's; 0: off)
dropout: {p: 0.0, fill: null}            # RayDropout: no echo, reads fill (null: clip.high) (not the paper's; 0: off)
