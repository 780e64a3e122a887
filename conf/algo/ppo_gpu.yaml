# PPO for large batches on the GPU (not the paper's): 4,096 robots x 24 control steps = 98,304
# frames per iteration (env.num_envs=4096, env.backend=warp, device=cuda; +gpu=warp sets all
# of them with this file). The batch-size settings are legged_gym's LeggedRobotCfgPPO (rsl_rl's
# PPO): 5 epochs of 4 minibatches (24,576 frames each), value-loss weight 1, gradient norm 1,
# entropy 0.01. Its learning rate starts at 1e-3 and follows the KL (schedule: adaptive,
# desired_kl 0.01); here it stays fixed at 5e-4, the value legged_gym's config lists beside
# it (algo.desired_kl=0.01 gives the adaptive rate; not measured on the GPU yet). gamma and lmbda stay the paper's: they are per control step, and ours is 100 Hz
# (legged_gym's 50 Hz), so legged_gym's 0.99 / 0.95 would halve the horizon.
defaults: [ppo_schema, _self_]
gamma: 0.996
lmbda: 0.95
clip_epsilon: 0.2
critic_coeff: 1.0        # rsl_rl's value_loss_coef
entropy_coeff: 0.01
lr: 5.0e-4
epochs: 5
minibatches: 4
max_grad_norm: 1.0
rollout_steps: 24        # legged_gym's num_steps_per_env (0.24 s at 100 Hz)
normalize_advantage: true
advantage_every_epoch: false
symmetry: none          # the mirror augmentation (conf/algo/ppo.yaml)
symmetry_coeff: 1.0
