"""Evaluation harness: scenarios -> rollouts -> metrics -> tables, plots, videos.

Modules (imported on demand; this package imports nothing heavy):

* ``scenarios`` -- ``conf/scenario`` and ``conf/study`` as validated data, and how a scenario
  overrides the env and sensor-pipeline configs.
* ``metrics`` -- pure numpy metric functions (success rate, MSE / mean / std of the error
  terms, pooling, Table IV ratios); the definitions of Tables III-V are in its docstring.
* ``rollout`` -- simulate a scenario's episodes on the batched env (first episode per sub-env).
* ``records`` -- per-episode records and per-scenario summaries; CSV / JSON files.
* ``tables`` -- Markdown tables with the paper's columns.
* ``plots`` -- Fig. 5, 7, 8-style PNGs and success-rate bars; ``python -m sparsevis.evaluation.plots``.
* ``video`` -- MP4 from a camera following the robot.
* ``scripted`` -- non-learned controllers (``policy=scripted``).
* ``plan`` -- every decision and check of a run, before any simulation.
* ``run`` -- the rollouts of one scenario of the plan.
* ``write`` -- a run's files: records, CSV / JSON, trajectories, plots, table, manifest.
* ``runner`` -- ``evaluate``: one evaluation run (plan, then per scenario run and write).
* ``gather`` -- ``python -m sparsevis.evaluation.gather <multirun dir>``.

The command line is ``python -m sparsevis.evaluate`` (``conf/evaluate.yaml``).
"""
