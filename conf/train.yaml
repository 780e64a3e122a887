# python -m sparsevis.train : PPO through the paper's curriculum (Sec. II-C).
# Every value can be overridden on the command line, e.g.
#   python -m sparsevis.train env.num_envs=32 algo.lr=1e-4 curriculum=uniform seed=3
defaults:
  - train_schema
  - env: paper
  - transforms: paper
  - algo: ppo
  - policy: perceptual
  - curriculum: paper
  - override hydra/job_logging: stdout   # Hydra writes no log file into the run directory
  - _self_

# Training adds a cost on falling to the paper's reward (Table I): with r_v = 0 for standing
# and negative for flailing, a policy without it learns to fall at once (docs/decisions.md).
env:
  reward:
    fall_penalty: -50.0

seed: 0
run_dir: runs/${now:%Y-%m-%d_%H-%M-%S}   # refused if it already holds a run (use resume=)
resume: null          # a run directory to continue exactly where it stopped (one without a checkpoint starts over)
overwrite: false      # true: replace the run that run_dir holds (its log, checkpoints, configs)
init_from: null       # a policy file / checkpoint to start from (e.g. with curriculum.start=alpha)
fork_from: null       # a run's last.pt (or run directory) to branch from: its weights, optimizer, curriculum, counters and terrain levels, under this command line's config
distill_from: null    # a teacher policy (+teacher=privileged) whose actions the policy learns instead of PPO's (+student=distill)
stage: null           # shortcut: train this curriculum stage alone (e.g. stage=alpha init_from=...)
total_frames: null    # stop after this many frames in all (null: when the curriculum finishes)
max_hours: null       # stop after this wall-clock time (a checkpoint is written first)
checkpoint_every: 20  # PPO iterations between periodic checkpoints (checkpoints/last.pt)
snapshot_every: null  # iterations between kept policy snapshots (checkpoints/frames_<N>.pt; null: none)
progress: true        # tqdm progress bar
# Where the learner (policy, GAE, PPO loss) runs: cpu | cuda | cuda:N. cuda needs a CUDA build
# of torch and env.backend=warp, whose worlds then step on the same GPU (docs/warp.md).
device: cpu

collector:
  workers: auto       # processes stepping environments (auto: one per CPU core); 1 = in-process
  threads_per_worker: 1
  backend: local      # local (torchrl's Collector / MultiSyncCollector) | ray (torchrl's RayCollector, sparsevis/distributed.py)
  ray:                # collector.backend=ray only
    address: null     # null: start a local Ray instance; auto or ray://<head>:10001: join a running cluster
    num_cpus_per_worker: 1
    object_store_memory_mb: 256   # a local instance's object store (batches are a few MB)

logger:
  backend: csv        # csv (train_log.csv) | tensorboard | wandb (through torchrl's loggers, also writing the csv)
  project: sparsevis
  offline: false      # wandb: write the run under logs/wandb/ only (wandb sync uploads it later)

hydra:
  run:
    dir: ${sv_run_dir:${resume},${run_dir}}
  sweep:  # run_dir= names a sweep's root (each job in <run_dir>/<job number>)
    dir: ${run_dir}
    subdir: ${hydra.job.num}
  output_subdir: null  # the resolved config is written by sparsevis.train after its checks
  job:
    chdir: false
