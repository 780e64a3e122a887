# The proprioceptive-only baseline (Sec. III-A): the same policy without the rays.
defaults: [network_schema, _self_]   # the schema: sparsevis/schema/
name: blind
obs_keys: [proprio]
hidden: [128, 256, 128]
init_std: 1.0
min_std: 0.2
critic_obs_keys: null    # the value function's inputs; null: obs_keys (+critic=privileged: an asymmetric critic)
