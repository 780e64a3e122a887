"""PPO training, one module per concern (``python -m sparsevis.train`` is its Hydra front).

Modules (this package imports none of them; import the one you need):

* ``checks`` -- ``check_config``, ``resolve_workers``, ``resolve_device``: a bad config fails
  before any simulation (``device=cuda`` on a CPU torch, ``collector.workers=2`` on Warp, ...).
* ``factories`` -- a collector worker's env, the collector, the learner (actor-critic, loss,
  GAE, optimiser).
* ``update`` -- ``ppo_update``: GAE and the clipped-PPO epochs of one batch.
* ``statistics`` -- ``batch_statistics``: a batch's episode, fall, reward and terrain columns.
* ``train_log`` -- ``train_log.csv`` (``CSVLog``, ``LOG_COLUMNS``, header upgrade, truncation).
* ``run_dir`` -- ``resumed_config``, ``prepare_run_dir``, ``prepare``: the run directory.
* ``loop`` -- ``train``: the loop, checkpoints, resume from ``last.pt``.
"""
