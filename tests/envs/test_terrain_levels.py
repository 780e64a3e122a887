"""Terrain levels (legged_gym's terrain curriculum): the maths, the checks, and the env."""

import numpy as np
import pytest

from sparsevis.envs import make_env
from sparsevis.envs.factory import default_env_config
from sparsevis.envs.terrain_levels import TerrainLevels, level_range, next_level, validate_terrain_levels

LEVELS = {"n_levels": 4, "start_level": 3, "promote_distance": 1.0,
          "params": {"stairs": {"riser": [0.02, 0.18]}}}


def test_the_levels_split_the_range_into_equal_slices_from_easiest_to_hardest():
    slices = [level_range(0.02, 0.18, level, 4) for level in range(4)]
    assert slices[0] == pytest.approx([0.02, 0.06]) and slices[-1] == pytest.approx([0.14, 0.18])
    for (lo, hi), (nxt_lo, _) in zip(slices, slices[1:]):
        assert hi == pytest.approx(nxt_lo)  # contiguous: every riser height is some level's


def test_a_fall_moves_one_level_down_and_walking_past_the_obstacle_one_level_up():
    kw = {"promote_distance": 1.0}
    assert next_level(2, 4, fell=True, progress=3.0, **kw) == 1  # a fall wins over the distance
    assert next_level(0, 4, fell=True, progress=0.0, **kw) == 0  # no level below 0
    assert next_level(2, 4, fell=False, progress=1.0, **kw) == 3
    assert next_level(3, 4, fell=False, progress=5.0, **kw) == 3  # the top level stays
    assert next_level(2, 4, fell=False, progress=0.4, **kw) == 2  # timed out short of it


def test_only_the_listed_parameters_of_the_drawn_kind_are_narrowed():
    base = default_env_config()["terrain"]
    levels = TerrainLevels({**LEVELS, "start_level": 1})
    cfg = levels.terrain_config("stairs", base)
    assert cfg["stairs"]["riser"] == pytest.approx([0.06, 0.10])
    assert cfg["stairs"]["tread"] == base["stairs"]["tread"]
    assert cfg["step"] == base["step"] and base["stairs"]["riser"] == [0.10, 0.20]  # base untouched
    assert levels.terrain_config("flat", base) is base and levels.level("flat") == -1
    assert levels.update("stairs", fell=False, progress=2.0) == 2


@pytest.mark.parametrize("change, message", [
    ({"params": {"flat": {"riser": [0.02, 0.2]}}}, "not an obstacle terrain"),
    ({"params": {"stairs": {"rise": [0.02, 0.2]}}}, "has no parameter 'rise'"),
    ({"params": {"stairs": {"riser": [0.2, 0.02]}}}, "easiest <= hardest"),
    ({"params": {"stairs": {"riser": [0.0, 0.2]}}}, "level 0 of stairs is not a valid terrain"),
    ({"start_level": 4}, "start_level=4 must be an integer in [0, 3]"),
    ({"promote_distance": -1}, "promote_distance=-1"),
    ({"n_level": 4}, "unknown keys ['n_level']"),
])
def test_a_bad_level_config_is_refused_naming_the_value(change, message):
    base = default_env_config()["terrain"]
    with pytest.raises(ValueError) as err:
        validate_terrain_levels({**LEVELS, **change}, base)
    assert message in str(err.value)


def test_the_paper_env_has_no_levels_and_reports_level_minus_one():
    env = make_env(num_envs=1, terrain="stairs", vx=0.5)
    td = env.reset()
    assert int(td["task", "level"]) == -1
    assert 0.10 <= env.tasks[0].terrain.params["riser"] <= 0.20
    env.close()


def test_every_fall_moves_the_robot_one_level_down_and_its_risers_follow():
    cfg = default_env_config()
    cfg.update(num_envs=1, terrain_levels=LEVELS)
    cfg["task"] = {**cfg["task"], "terrain": "stairs", "vx": [0.5, 0.5]}
    # A minimum base height above the spawn height: every episode is a fall on its first step.
    cfg["termination"] = {**cfg["termination"], "min_base_height": 1.0}
    env = make_env(cfg, seed=0)
    td = env.reset()
    levels, risers = [], []
    for _ in range(5):
        levels.append(int(td["task", "level"]))
        risers.append(env.tasks[0].terrain.params["riser"])
        td = env.step(td.set("action", env.action_spec.zero()))
        assert bool(td["next", "terminated"])
        td = env.reset(td["next"].set("_reset", td["next", "done"].clone()))
    env.close()
    assert levels == [3, 2, 1, 0, 0]
    for level, riser in zip(levels, risers):
        lo, hi = level_range(0.02, 0.18, level, 4)
        assert lo <= riser <= hi
    assert np.all(np.diff(risers[:4]) < 0)  # lower levels, lower risers
