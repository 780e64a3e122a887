# The paper's policy: s = [s_p, s_e] -> MLP [128, 256, 128] -> desired joint offsets.
defaults: [network_schema, _self_]   # the schema: sparsevis/schema/
name: perceptual
obs_keys: [proprio, rays]
hidden: [128, 256, 128]
init_std: 1.0            # initial action std
min_std: 0.2             # the paper's minimum policy noise, a floor on the learnable std
critic_obs_keys: null    # the value function's inputs; null: obs_keys (+critic=privileged: an asymmetric critic)
