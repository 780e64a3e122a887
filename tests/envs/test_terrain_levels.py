"""Terrain levels (legged_gym's terrain curriculum): the maths, the checks, and the env."""

import numpy as np
import pytest

from sparsevis.envs import make_env
from sparsevis.envs.factory import default_env_config
from sparsevis.envs.terrain import TERRAIN_KINDS
from sparsevis.envs.terrain_levels import (
    EpisodeEnd,
    TerrainLevels,
    initial_level_legged_gym,
    level_range,
    levels_checkpoint,
    levels_from_checkpoint,
    next_level,
    next_level_legged_gym,
)
from sparsevis.schema import EnvConfig, check_rules

LEVELS = {"n_levels": 4, "start_level": 3, "promote_distance": 1.0, "params": {"stairs": {"riser": [0.02, 0.18]}}}
LEGGED_GYM = {
    "rule": "legged_gym",
    "n_levels": 10,
    "max_init_level": 5,
    "params": {"stairs": {"riser": [0.02, 0.20]}, "step": {"height": [0.02, 0.20]}},
}
STAIRS, STEP = TERRAIN_KINDS.index("stairs"), TERRAIN_KINDS.index("step")


def validate_terrain_levels(levels, terrain) -> None:
    """``env.terrain_levels`` held to the env schema (with the terrain its levels narrow)."""
    check_rules(EnvConfig, {"terrain": terrain, "terrain_levels": levels}, "env")


def _end(**kw) -> EpisodeEnd:
    return EpisodeEnd(
        **{"fell": False, "progress": 0.0, "distance": 0.0, "command_speed": 0.0, "course_length": 0.0, **kw}
    )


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
    assert levels.update("stairs", _end(progress=2.0)) == 2


@pytest.mark.parametrize(
    "change, message",
    [
        ({"params": {"flat": {"riser": [0.02, 0.2]}}}, "not an obstacle terrain"),
        ({"params": {"stairs": {"rise": [0.02, 0.2]}}}, "has no parameter 'rise'"),
        ({"params": {"stairs": {"riser": [0.2, 0.02]}}}, "easiest <= hardest"),
        ({"params": {"stairs": {"riser": [0.0, 0.2]}}}, "level 0 of stairs is not a valid terrain"),
        ({"start_level": 4}, "start_level=4 must be an integer in [0, 3]"),
        ({"promote_distance": -1}, "promote_distance=-1"),
        ({"n_level": 4}, "env.terrain_levels.n_level=4: Key 'n_level' not in 'ProgressLevelsConfig'"),
        ({"rule": "games"}, "env.terrain_levels.rule='games' must be one of ['progress', 'legged_gym']"),
        ({"rule": "legged_gym"}, "env.terrain_levels.start_level=3: Key 'start_level' not in 'LeggedGymLevelsConfig'"),
    ],
)
def test_a_bad_level_config_is_refused_naming_the_value(change, message):
    base = default_env_config()["terrain"]
    with pytest.raises(ValueError) as err:
        validate_terrain_levels({**LEVELS, **change}, base)
    assert message in str(err.value)


@pytest.mark.parametrize(
    "fraction, allowed",
    [(0.0, r"must be in \(0, 1\]"), (1.5, r"must be in \(0, 1\]"), (float("nan"), "must be a finite number")],
)
def test_a_promote_fraction_outside_zero_to_one_is_refused(fraction, allowed):
    # a nan passes every bound, so the walker's finite check (first) is what refuses it
    with pytest.raises(ValueError, match=r"env.terrain_levels.promote_fraction=.* " + allowed):
        validate_terrain_levels({**LEGGED_GYM, "promote_fraction": fraction}, default_env_config()["terrain"])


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


# -- legged_gym's rule (legged_robot.py: _update_terrain_curriculum, _get_env_origins) -------
def _lg(level, distance, *, speed=0.6, course=5.0, n=10, seed=0):
    return next_level_legged_gym(
        level,
        n,
        distance=distance,
        command_speed=speed,
        episode_length_s=8.0,
        course_length=course,
        rng=np.random.default_rng(seed),
    )


def test_legged_gym_promotes_past_half_the_course_and_demotes_short_of_half_the_command():
    assert _lg(3, 2.51) == 4 and _lg(3, 2.5) != 4  # move_up = distance > env_length / 2 (strict)
    # move_down = distance < |v_cmd| * max_episode_length_s * 0.5: 0.6 m/s * 8 s * 0.5 = 2.4 m
    assert _lg(3, 2.39, course=10.0) == 2 and _lg(3, 2.4, course=10.0) == 3
    assert _lg(3, 2.1, speed=1.0, course=4.0) == 4  # promoted although short of half the command
    assert _lg(0, 0.0) == 0  # clipped at level 0
    assert _lg(3, 0.0, speed=0.0) == 3  # a standing command never demotes


def test_legged_gym_promote_fraction_one_promotes_only_past_the_course_end():
    # course end 5 m from the spawn: half of it (legged_gym) promotes at 2.6 m, fraction 1 not
    def lg(distance, fraction):
        return next_level_legged_gym(
            3, 10, distance=distance, command_speed=0.2, episode_length_s=8.0, course_length=5.0,
            rng=np.random.default_rng(0), promote_fraction=fraction,
        )  # fmt: skip

    assert lg(2.6, 0.5) == 4 and lg(2.6, 1.0) == 3 and lg(5.01, 1.0) == 4
    levels = TerrainLevels(
        {**LEGGED_GYM, "promote_fraction": 1.0}, episode_length_s=8.0, initial=[3] * len(TERRAIN_KINDS)
    )
    assert levels.update("stairs", _end(distance=4.9, command_speed=0.2, course_length=5.0)) == 3
    assert levels.update("stairs", _end(distance=5.1, command_speed=0.2, course_length=5.0)) == 4


def test_legged_gym_sends_a_robot_that_solves_the_top_level_to_a_random_level():
    rng = np.random.default_rng(0)
    after_top = [
        next_level_legged_gym(9, 10, distance=9.0, command_speed=0.6, episode_length_s=8.0, course_length=5.0, rng=rng)
        for _ in range(400)
    ]
    assert set(after_top) == set(range(10))  # randint_like(levels, max_terrain_level): 0 .. 9
    assert _lg(8, 9.0) == 9  # below the top: one level up


def test_legged_gym_start_levels_are_uniform_up_to_max_init_level():
    rng = np.random.default_rng(0)
    draws = [initial_level_legged_gym(5, rng) for _ in range(600)]
    assert set(draws) == set(range(6))  # randint(0, max_init_terrain_level + 1)
    assert np.all(np.abs(np.bincount(draws) / 600 - 1 / 6) < 0.05)
    levels = [TerrainLevels(LEGGED_GYM, episode_length_s=8.0, seed=s) for s in range(40)]
    starts = {(lv.level("stairs"), lv.level("step")) for lv in levels}
    assert all(0 <= a <= 5 and 0 <= b <= 5 for a, b in starts) and len(starts) > 10  # per kind
    assert (
        TerrainLevels(LEGGED_GYM, episode_length_s=8.0, seed=3).levels_vector().tolist()
        == TerrainLevels(LEGGED_GYM, episode_length_s=8.0, seed=3).levels_vector().tolist()
    )  # seeded
    with pytest.raises(ValueError, match=r"^env\.episode_length_s=None: rule legged_gym .* needs the episode length"):
        TerrainLevels(LEGGED_GYM)
    with pytest.raises(ValueError, match=r"^env\.episode_length_s=0\.0: rule legged_gym"):
        TerrainLevels(LEGGED_GYM, episode_length_s=0.0)
    assert (
        TerrainLevels(
            {k: v for k, v in LEGGED_GYM.items() if k != "max_init_level"}, episode_length_s=8.0
        ).max_init_level
        == 5
    )  # legged_gym's 5 of 10 levels


def test_initial_levels_replace_the_start_levels_and_are_checked():
    vector = [-1, 7, -1, 2, -1, -1, -1]
    levels = TerrainLevels(LEGGED_GYM, episode_length_s=8.0, initial=vector)
    assert levels.levels_vector().tolist() == vector
    assert levels.update("stairs", _end(distance=0.0, command_speed=0.6, course_length=5.0)) == 1
    assert levels.level("step") == 7  # one kind's episode moves that kind alone
    message = r"^initial_levels: robot 0's level of step=10 must lie in \[0, 9\] \(env.terrain_levels.n_levels=10\)$"
    with pytest.raises(ValueError, match=message):
        TerrainLevels(LEGGED_GYM, episode_length_s=8.0, initial=[-1, 10, -1, 2, -1, -1, -1])
    with pytest.raises(ValueError, match=r"^initial_levels of shape \[1, 2\] must hold one level per terrain kind"):
        TerrainLevels(LEGGED_GYM, episode_length_s=8.0, initial=[1, 2])


def test_checkpoint_levels_come_back_row_for_row_matched_by_kind():
    levels = np.arange(3 * len(TERRAIN_KINDS)).reshape(3, -1)
    entry = levels_checkpoint(levels)
    assert np.array_equal(levels_from_checkpoint(entry, 3), levels)
    reordered = {"kinds": ["stairs", "step"], "levels": levels[:, [STAIRS, STEP]].tolist()}
    back = levels_from_checkpoint(reordered, 3)
    assert np.array_equal(back[:, [STAIRS, STEP]], levels[:, [STAIRS, STEP]]) and back[0, 0] == -1
    assert levels_checkpoint(None) is None and levels_from_checkpoint(None, 3) is None
    with pytest.raises(
        ValueError, match=r"^checkpoint_levels of shape \[3, 7\] must hold one row per robot \(env.num_envs=4\)"
    ):
        levels_from_checkpoint(entry, 4)


def test_steps_follow_legged_gyms_levels_end_to_end_from_given_initial_levels():
    """Steps under legged_gym's rule: robots that fall at once (a minimum base height above
    the spawn height) walk 0 m < half the commanded distance, one level down per episode;
    each starts from its own given levels and reports every kind's level."""
    cfg = default_env_config()
    cfg.update(num_envs=2, terrain_levels=LEGGED_GYM)
    cfg["task"] = {**cfg["task"], "terrain": "step", "vx": [0.5, 0.5]}
    cfg["termination"] = {**cfg["termination"], "min_base_height": 1.0}
    initial = np.full((2, len(TERRAIN_KINDS)), -1)
    initial[:, STEP], initial[:, STAIRS] = (4, 2), (9, 8)
    env = make_env(cfg, seed=0, initial_levels=initial)
    td = env.reset()
    seen = []
    for _ in range(4):
        assert td["task", "levels"][:, STAIRS].tolist() == [9, 8]  # no stairs episode: unchanged
        step_levels = td["task", "levels"][:, STEP].tolist()
        assert td["task", "level"].squeeze(-1).tolist() == step_levels
        for i, task in enumerate(env.tasks):
            lo, hi = level_range(0.02, 0.20, step_levels[i], 10)
            assert lo <= task.terrain.params["height"] <= hi
            assert float(td["task", "obstacle_height"][i]) == pytest.approx(task.terrain.params["height"])
        seen.append(step_levels)
        td = env.step(td.set("action", env.action_spec.zero()))
        assert td["next", "terminated"].all()
        td = env.reset(td["next"].set("_reset", td["next", "done"].clone()))
    env.close()
    assert seen == [[4, 2], [3, 1], [2, 0], [1, 0]]
    with pytest.raises(
        ValueError, match=r"^initial_levels of shape \[1, 7\] must be \[env.num_envs=2, 7 terrain kinds\]"
    ):
        make_env(cfg, initial_levels=initial[:1])
    bad = initial.copy()
    bad[1, STEP] = 10
    with pytest.raises(ValueError, match=r"^initial_levels: robot 1's level of step=10 must lie in \[0, 9\]"):
        make_env(cfg, initial_levels=bad)
    with pytest.raises(ValueError, match=r"^initial_levels given but env.terrain_levels=None"):
        make_env({**cfg, "terrain_levels": None}, initial_levels=initial)


# -- revisits: a share of episodes at a random lower level, which move no level ------------
def _stairs_at(level: int) -> list[int]:
    vector = [-1] * len(TERRAIN_KINDS)
    vector[STAIRS], vector[STEP] = level, 0
    return vector


def test_revisits_draw_that_share_of_episodes_uniformly_below_the_robots_level():
    vector = _stairs_at(6)
    levels = TerrainLevels({**LEGGED_GYM, "revisit_fraction": 0.25}, episode_length_s=8.0, initial=vector, seed=0)
    draws = np.array([levels.draw_level("stairs") for _ in range(4000)])
    assert set(draws.tolist()) == set(range(7))  # every level up to its own, none above it
    assert abs(np.mean(draws < 6) - 0.25) < 0.03  # 4,000 Bernoulli(0.25): sd 0.007
    below = np.bincount(draws[draws < 6], minlength=6) / np.sum(draws < 6)
    assert np.all(np.abs(below - 1 / 6) < 0.04)  # uniform in 0 .. 5
    assert levels.level("stairs") == 6 and levels.draw_level("flat") == -1
    base = default_env_config()["terrain"]
    assert levels.terrain_config("stairs", base, 1)["stairs"]["riser"] == pytest.approx([0.038, 0.056])
    assert levels.terrain_config("stairs", base)["stairs"]["riser"] == pytest.approx([0.128, 0.146])


def test_a_revisit_moves_no_level_and_the_next_episode_at_the_robots_level_does():
    levels = TerrainLevels({**LEGGED_GYM, "revisit_fraction": 0.5}, episode_length_s=8.0, initial=_stairs_at(9), seed=1)
    short = _end(distance=0.5, command_speed=0.6, course_length=5.0)  # short of half the command: down
    moves = []
    while levels.level("stairs") > 0:
        drawn, own = levels.draw_level("stairs"), levels.level("stairs")
        moves.append((drawn < own, levels.update("stairs", short) - own))
    assert {m for revisit, m in moves if revisit} == {0}
    assert [m for revisit, m in moves if not revisit] == [-1] * 9  # from 9 down to 0
    assert any(revisit for revisit, _ in moves)
    # at level 0 there is nothing below: no revisit, and a short walk keeps it at 0
    bottom = TerrainLevels({**LEGGED_GYM, "revisit_fraction": 0.9}, episode_length_s=8.0, initial=_stairs_at(0))
    assert {bottom.draw_level("stairs") for _ in range(50)} == {0}


def test_no_revisit_share_draws_nothing_so_the_rules_draws_are_unchanged():
    lv = [
        TerrainLevels({**LEGGED_GYM, **extra}, episode_length_s=8.0, seed=4)
        for extra in ({}, {"revisit_fraction": 0.0})
    ]
    top = _end(distance=9.0, command_speed=0.6, course_length=5.0)
    for levels in lv:
        for _ in range(30):  # climbs to the top and is sent to random levels: the rule's own draws
            levels.draw_level("stairs")
            levels.update("stairs", top)
    assert lv[0].levels_vector().tolist() == lv[1].levels_vector().tolist()
    assert lv[0]._rng.random() == lv[1]._rng.random()


@pytest.mark.parametrize("fraction", [1.0, -0.1])
def test_a_revisit_fraction_outside_zero_to_one_is_refused(fraction):
    with pytest.raises(ValueError, match=r"env.terrain_levels.revisit_fraction=.* must be in \[0, 1\)"):
        validate_terrain_levels({**LEGGED_GYM, "revisit_fraction": fraction}, default_env_config()["terrain"])
    with pytest.raises(ValueError, match=r"env.terrain_levels.revisit_fraction=.* must be in \[0, 1\)"):
        validate_terrain_levels({**LEVELS, "revisit_fraction": fraction}, default_env_config()["terrain"])


def test_revisited_stairs_have_the_lower_levels_risers_and_leave_the_robots_level_end_to_end():
    """Robots that fall at once (a minimum base height above the spawn height) go one level
    down per episode at their own level, and stay after a revisit, whose risers are from the
    revisited level's slice; ``("task", "level")`` is the drawn level, ``("task", "levels")``
    the robot's."""
    cfg = default_env_config()
    cfg.update(num_envs=1, terrain_levels={**LEGGED_GYM, "revisit_fraction": 0.5})
    cfg["task"] = {**cfg["task"], "terrain": "stairs", "vx": [0.5, 0.5]}
    cfg["termination"] = {**cfg["termination"], "min_base_height": 1.0}
    initial = np.full((1, len(TERRAIN_KINDS)), -1)
    initial[0, STAIRS], initial[0, STEP] = 9, 9
    env = make_env(cfg, seed=0, initial_levels=initial)
    td = env.reset()
    seen = []
    for _ in range(12):
        drawn, own = int(td["task", "level"]), int(td["task", "levels"][0, STAIRS])
        lo, hi = level_range(0.02, 0.20, drawn, 10)
        assert lo <= env.tasks[0].terrain.params["riser"] <= hi
        td = env.step(td.set("action", env.action_spec.zero()))
        assert bool(td["next", "terminated"])
        td = env.reset(td["next"].set("_reset", td["next", "done"].clone()))
        seen.append((drawn, own, int(td["task", "levels"][0, STAIRS])))
    env.close()
    for drawn, own, after in seen:
        assert drawn <= own and after == (own if drawn < own else max(own - 1, 0))
    assert any(d < o for d, o, _ in seen) and any(d == o for d, o, _ in seen)
