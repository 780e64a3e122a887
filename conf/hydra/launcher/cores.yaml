# @package _global_
# Local sweeps in parallel (hydra-joblib-launcher): as many jobs at once as usable cores, each
# pinned to a core of its own (sparsevis.sweeps.PinCores), e.g.
#   python -m sparsevis.train -m hydra/launcher=cores seed=0,1
defaults:
  - /hydra/launcher/joblib@hydra.launcher  # the plugin's schema, extended below
  - _self_
hydra:
  launcher:
    n_jobs: -1               # one job per usable core
    prefer: processes        # loky worker processes (each imports torch once, then runs jobs)
  callbacks:
    pin_cores:
      _target_: sparsevis.sweeps.PinCores
      lock_dir: ${hydra.sweep.dir}/.cores
