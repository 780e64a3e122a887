# PPO (Table II). Names follow torchrl's ClipPPOLoss / GAE arguments.
defaults: [ppo_schema, _self_]   # the schema: sparsevis/schema/
gamma: 0.996
lmbda: 0.95
clip_epsilon: 0.2
critic_coeff: 0.5        # c_1
entropy_coeff: 0.01      # c_2
lr: 2.0e-4               # Adam alpha
epochs: 4                # N learning epochs
minibatches: 4           # N mini batches
max_grad_norm: 0.5
rollout_steps: 100       # control steps per environment per iteration (1 s of simulated time)
normalize_advantage: true
advantage_every_epoch: false  # GAE once per iteration (raisimGymTorch); true: before every epoch (torchrl's recipe)
desired_kl: null         # null: lr fixed (the paper's); e.g. 0.01: rsl_rl's adaptive rate, x/÷1.5 per minibatch to keep KL near it (not the paper's)
symmetry: none          # none (the paper's) | augment: each minibatch with its left-right mirror (rsl_rl's) | augment_and_loss: and the mirror loss
symmetry_coeff: 1.0     # the mirror loss's coefficient (augment_and_loss)
