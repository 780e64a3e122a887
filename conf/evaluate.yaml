# python -m sparsevis.evaluate checkpoint=PATH (scenario=NAME | study=NAME) [key=value ...]
# See sparsevis/evaluate.py and sparsevis/evaluation/runner.py.
defaults:
  - evaluate_schema
  - env: paper           # policy=scripted's env; a checkpoint brings its own, but its test course
                         # (terrain, termination, spawn_height, runaway) is always this one's
                         # (sparsevis/evaluation/plan.py, TEST_COURSE_KEYS)
  - transforms: paper    # the sensor pipeline for policy=scripted; a checkpoint brings its own
  - policy: checkpoint   # checkpoint | scripted (conf/policy/; perceptual and blind are training's)
  - scenario: null       # scenario=NAME: a file of conf/scenario/ (mounted at `scenario`)
  - study: null          # study=NAME: a file of conf/study/ (mounted at `study`)
  - _self_
  - override hydra/job_logging: stdout

checkpoint: null         # policy file or run directory (sparsevis.policy.load_policy)

only: null               # run only these scenarios of the study (list of names)

seed: 0                  # episode j of every scenario: env and sensor-noise seed seed + j (>= 0)
batch_envs: 60           # sub-environments simulated at once (repetitions run in batches)
stop_at_goal: true       # end an obstacle episode when its goal line is passed (rollout.py)
# Initial-state noise of every episode (env.init_noise: uniform, rad). With none, the
# deterministic policy repeats one episode on flat ground (every repetition starts in the
# same state); null keeps the policy's own (0). env.init_noise.* on the command line wins.
init_noise: {joint_pos: 0.05, base_yaw: 0.05}
skip_s: 1.0              # s, error statistics ignore the first skip_s of every episode
out: null                # output dir; default runs/eval/<checkpoint-name>/<study-or-scenario> (runs/ is git-ignored)
overwrite: false         # replace an earlier result in out

# Scenario overrides applied to every scenario of the run, study or single scenario (null:
# keep the scenario's value). With scenario=NAME, scenario.<key>=... works too.
repetitions: null
episode_length_s: null
noise_std: null
ablate: null
vx: null
vy: null
yaw_lead: null
goal: null
terrain_params: null

# Command-line env.* and transforms.* overrides (e.g. transforms.noise.std=0.03) apply to
# the checkpoint's env / sensor configs too, and transforms.* ones after the scenario's
# noise and ablation (see sparsevis/evaluation/runner.py).

plots: true              # PNG figures (plots.py)
plot_opts: {width: 1200, height: 900, dpi: 150}
save_trajectories: true  # scenarios/<name>/trajectories.npz
video: false             # MP4 of episode 0 of the first scenario (or video_opts.scenarios)
video_opts:
  scenarios: null        # list of scenario names to film; null: the first
  env_index: 0
  frame_every: 4         # control steps per frame: 25 fps at 100 Hz control (real time)
  fps: null              # null: real time
  width: 320
  height: 240
  distance: 3.0          # m from the base
  azimuth: 90.0          # deg; 90 = side view of a course along +x
  elevation: -20.0       # deg

hydra:
  output_subdir: null    # Hydra writes nothing into the results; we write config.yaml
  run:
    dir: .
  sweep:  # out= names a sweep's root (each job in <out>/<job number>_<overrides>)
    dir: ${sv_or:${out},runs/eval/multirun/${now:%Y-%m-%d_%H-%M-%S}}
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}
  job:
    chdir: false
    config:
      override_dirname:
        exclude_keys: [out]
