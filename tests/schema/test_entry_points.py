"""Refusals that only the schema states now (issue 15): each reaches the command line
(``compose``), a ``make_env`` dict and a saved config (``upgrade_env_config``) with the same
message, naming the key, the value and what is allowed, before anything is built."""

from __future__ import annotations

import copy

import pytest

from sparsevis.config import compose
from sparsevis.envs.factory import default_env_config, make_env, upgrade_env_config
from sparsevis.envs.robot import BODY_NAMES

LEVELS = "{n_levels: 4, start_level: 0, promote_distance: 1.0, params: {PARAMS}}"

CASES = [
    (
        "terrain.max_boxes",
        10,
        "env.terrain.alternating_stairs: needs up to 14 boxes but env.terrain.max_boxes = 10; "
        "raise max_boxes to >= 14 or shrink the course",
    ),
    (
        "terrain.ground_size",
        [50.0, 1.0],
        "env.terrain.ground_size: y half-size 1.0 m is narrower than env.terrain.half_width = 2.0 m",
    ),
    (
        "termination.contact_bodies",
        ["base", "LF_FOOT"],
        f"env.termination.contact_bodies=['base', 'LF_FOOT'] names ['LF_FOOT'], not bodies of the robot; "
        f"allowed: {list(BODY_NAMES)}",
    ),
    (
        "terrain_levels",
        {"n_levels": 4, "start_level": 0, "promote_distance": 1.0, "params": {"flat": {"riser": [0.02, 0.2]}}},
        "env.terrain_levels.params.flat: not an obstacle terrain; allowed: "
        "['step', 'ramp', 'stairs', 'barriers', 'ditches', 'alternating_stairs']",
    ),
    (
        "terrain_levels",
        {"n_levels": 4, "start_level": 0, "promote_distance": 1.0, "params": {"stairs": {"rise": [0.02, 0.2]}}},
        "env.terrain_levels.params.stairs.rise: stairs has no parameter 'rise'; allowed: "
        "['landing_length', 'n_steps', 'riser', 'tread']",
    ),
    (
        "terrain_levels",
        {"n_levels": 4, "start_level": 0, "promote_distance": 1.0, "params": {"stairs": {"riser": [0.0, 0.2]}}},
        "env.terrain_levels: level 0 of stairs is not a valid terrain: env.terrain.stairs.riser=[0.0, 0.05] "
        "must be a number or a [low, high] pair with low <= high, each in (0, 0.5] m",
    ),
    ("terrain_levels", 5, "env.terrain_levels=5 must be null or a mapping (its keys: those of its rule)"),
]


def _override(key, value) -> str:
    if isinstance(value, dict):  # the command line's flow mapping
        params = ", ".join(
            f"{k}: {{{', '.join(f'{n}: {v}' for n, v in r.items())}}}" for k, r in value["params"].items()
        )
        return f"env.{key}=" + LEVELS.replace("PARAMS", params)
    return f"env.{key}={value}".replace("'", "").replace(" ", "")


@pytest.mark.parametrize("key, value, message", CASES)
def test_the_schema_refuses_it_at_composition(key, value, message):
    with pytest.raises(ValueError) as err:
        compose("train", [_override(key, value)])
    assert str(err.value) == message


@pytest.mark.parametrize("key, value, message", CASES)
@pytest.mark.parametrize("entry", [make_env, upgrade_env_config])
def test_the_schema_refuses_it_in_a_make_env_dict_and_a_saved_config(entry, key, value, message):
    cfg = copy.deepcopy(default_env_config())
    *parents, leaf = key.split(".")
    node = cfg
    for part in parents:
        node = node[part]
    node[leaf] = value
    with pytest.raises(ValueError) as err:
        entry(cfg)
    assert str(err.value) == message


@pytest.mark.parametrize(
    "overrides, message",
    [
        (
            ["policy=scripted", "scenario=flat_vx05", "env.backend=warp"],
            "env.backend='warp': evaluation runs on the CPU env only (its records read each robot's MuJoCo "
            "state: fall causes, fore-foot positions, video); allowed: mujoco. A policy trained with "
            "env.backend=warp is evaluated there by default (the same task)",
        ),
        (
            ["policy=perceptual", "scenario=flat_vx05"],
            "policy='perceptual' is not an evaluation policy; allowed: policy=checkpoint (with "
            "checkpoint=PATH) or policy=scripted",
        ),
    ],
)
def test_the_evaluate_schema_refuses_it_before_the_plan_resolves_anything(overrides, message, tmp_path):
    from sparsevis.evaluation.plan import compose_evaluate, plan_evaluation
    from sparsevis.evaluation.scenarios import EvaluationError

    cfg, choices = compose_evaluate(overrides)
    with pytest.raises(EvaluationError) as err:
        plan_evaluation(cfg, choices, overrides, out=str(tmp_path / "out"))
    assert str(err.value) == message
    assert not (tmp_path / "out").exists()
