"""The simulation of an evaluation: one scenario (a row of the study) at a time, on the
batched env, with the plan's policy, seed and batch size (``rollout.run_scenario``)."""

from __future__ import annotations

from sparsevis.evaluation.plan import Plan
from sparsevis.evaluation.scenarios import Scenario


def run_row(plan: Plan, s: Scenario):
    """``(episodes, recorder)`` of scenario ``s``; the recorder holds video frames where the
    plan films this scenario, else it is None."""
    # Looked up at call time: tests replace rollout.run_scenario to prove nothing simulates.
    from sparsevis.evaluation.rollout import run_scenario

    ecfg, tcfg = plan.configs[s.name]
    video = None
    if plan.settings.video and s.name in plan.video_names:
        video = {k: v for k, v in plan.vopts.items()}
    return run_scenario(
        ecfg,
        tcfg,
        plan.policy,
        repetitions=s.repetitions,
        seed=plan.settings.seed,
        batch_envs=plan.settings.batch_envs,
        stop_at_goal=plan.settings.stop_at_goal,
        video=video,
    )
