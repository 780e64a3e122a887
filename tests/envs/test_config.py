"""make_env's config checks: a bad value fails before anything is built, with a message
naming the value and what is allowed; the configs come from the installed package."""

from __future__ import annotations

import copy
import math
import os
import subprocess
import sys

import pytest
import yaml

from _config_leaves import FINITE, number_leaves, with_leaf
from sparsevis.config import config_dir
from sparsevis.envs import batched, factory
from sparsevis.envs.factory import default_env_config, make_env

_DEFAULTS = default_env_config()


class Built(Exception):
    """Raised instead of building an env: validation let the config through."""


@pytest.fixture
def no_build(monkeypatch):
    def refuse(self, *args, **kwargs):
        raise Built("LocomotionEnv construction started: the config passed validation")

    def refuse_composer(*args, **kwargs):
        raise Built("build_composer_env called: the config passed validation")

    monkeypatch.setattr(batched.LocomotionEnv, "__init__", refuse)
    monkeypatch.setattr(batched, "build_composer_env", refuse_composer)
    # make_env composes conf/make_env.yaml (~0.2 s) as its schema on every call; serve the same
    # dict from memory (test_default_env_config_is_the_yaml_files pins it to the files).
    monkeypatch.setattr(factory, "default_env_config", lambda: copy.deepcopy(_DEFAULTS))


def edited(cfg: dict, path: str, value=None, delete: bool = False) -> dict:
    cfg = copy.deepcopy(cfg)
    *parents, leaf = path.split(".")
    node = cfg
    for p in parents:
        node = node[p]
    if delete:
        del node[leaf]
    else:
        node[leaf] = value
    return cfg


def fails(match_all, cfg=None, **kw) -> str:
    with pytest.raises(ValueError) as info:
        make_env(cfg, **kw)
    msg = str(info.value)
    for part in match_all:
        assert part in msg, f"{part!r} not in {msg!r}"
    return msg


def test_the_defaults_pass_validation(no_build):
    with pytest.raises(Built):
        make_env(num_envs=1)


def test_unknown_terrain(no_build):
    fails(
        ["'lava'", "terrain", "flat", "step", "ramp", "stairs", "barriers", "ditches", "alternating_stairs"],
        terrain="lava",
    )


@pytest.mark.parametrize("n", [0, 1, -3, 11.0])
def test_bad_number_of_rays(no_build, n):
    # 11.0: the schema's type error (an Integer field), the others the domain rule
    fails([f"n_rays={n!r}", "Integer" if isinstance(n, float) else ">= 2"], n_rays=n)


@pytest.mark.parametrize("fov", [-10, 0, 90, 120])
def test_field_of_view_outside_0_90_degrees(no_build, env_cfg, fov):
    fails([f"fov_deg={fov}", "(0, 90)"], edited(env_cfg, "sensor.fov_deg", fov))


def test_step_height_the_generator_cannot_build(no_build, env_cfg):
    fails(["terrain.step.height", "0.9", "(0, 0.5]"], edited(env_cfg, "terrain.step.height", [0.1, 0.9]))


def test_typo_in_a_reward_key(no_build, env_cfg):
    fails(["env.reward.c_taux=1", "c_tau", "c_qdot"], edited(env_cfg, "reward.c_taux", 1))


def test_typo_in_a_top_level_key(no_build, env_cfg):
    fails(["env.num_env=4", "num_envs"], edited(env_cfg, "num_env", 4))


def test_typo_in_a_terrain_block(no_build, env_cfg):
    fails(["'stairz'", "did you mean 'stairs'"], edited(env_cfg, "terrain.stairz", {}))


def test_unknown_make_env_keyword(no_build):
    fails(["'num_env'", "num_envs", "terrain", "n_rays"], num_env=4)


# Issue 15's env rows and make_env's shortcut: each was accepted and ended in NaN rewards or
# diverged physics. One rule refuses them (sparsevis.schema.check_finite, the walker's).
@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"vx": math.nan}, "env.task.vx=nan"),  # make_env(vx=float("nan"))
        ({"vx": [0.0, math.inf]}, "env.task.vx[1]=inf"),
        ({"episode_length_s": math.inf}, "env.episode_length_s=inf"),
    ],
)
def test_a_non_finite_make_env_keyword_is_refused(no_build, kwargs, key):
    assert fails([], **kwargs) == f"{key} {FINITE}"


@pytest.mark.parametrize(
    "path, value", [("reward.c_v", math.nan), ("robot.kp", math.inf), ("episode_length_s", math.inf)]
)
def test_a_non_finite_env_config_value_is_refused(no_build, env_cfg, path, value):
    assert fails([], edited(env_cfg, path, value)) == f"env.{path}={value!r} {FINITE}"


@pytest.mark.parametrize("bad", [math.inf, math.nan], ids=["inf", "nan"])
def test_every_number_of_the_env_config_refuses_inf_and_nan(no_build, env_cfg, bad):
    paths = list(number_leaves(env_cfg))
    assert {"physics_dt", "robot.kp", "sensor.position[2]", "terrain.ramp.slope_deg[1]"} <= set(paths)
    for path in paths:
        assert fails([], with_leaf(env_cfg, path, bad)) == f"env.{path}={bad!r} {FINITE}"


@pytest.mark.parametrize(
    "path, value, parts",
    [
        ("control_dt", 0.011, ["control_dt=0.011", "multiple", "physics_dt=0.0025"]),
        ("episode_length_s", -1.0, ["episode_length_s=-1.0", "> 0"]),
        ("goal", "middle", ["'middle'", "end", "first_block"]),
        ("termination.max_tilt", 4.0, ["max_tilt=4.0", "(0, pi]"]),
        ("sensor.max_distance", 0.0, ["max_distance=0.0", "> 0"]),
    ],
)
def test_other_bad_values(no_build, env_cfg, path, value, parts):
    fails(parts, edited(env_cfg, path, value))


@pytest.mark.parametrize("vx", [[0.7, 0.0]])
def test_inverted_command_range(no_build, vx):
    fails(["env.task.vx=[0.7, 0.0]", "low <= high"], vx=vx)


def test_make_env_leaves_the_callers_config_alone(no_build, env_cfg):
    cfg = copy.deepcopy(env_cfg)
    with pytest.raises(Built):
        make_env(cfg, num_envs=2, terrain="stairs", n_rays=5, vx=0.3)
    assert cfg == env_cfg


def test_make_env_hands_a_checked_env_config_to_the_env_as_it_is(monkeypatch, env_cfg):
    """A run's ``settings.env`` (an ``EnvConfig``) is not converted back to a mapping nor checked
    again; a shortcut over it gives a new checked config and leaves the caller's alone."""
    from sparsevis.schema import EnvConfig, typed

    given = []
    monkeypatch.setattr(batched.LocomotionEnv, "__init__", lambda self, cfg, *a, **k: given.append(cfg))
    settings = typed(EnvConfig, env_cfg, "env")
    make_env(settings)
    assert given[-1] is settings
    make_env(settings, num_envs=3, terrain="stairs")
    assert isinstance(given[-1], EnvConfig) and given[-1] is not settings
    assert (given[-1].num_envs, given[-1].task.terrain) == (3, "stairs")
    assert (settings.num_envs, settings.task.terrain) == (env_cfg["num_envs"], env_cfg["task"]["terrain"])
    with pytest.raises(ValueError, match="num_envs=0"):
        make_env(settings, num_envs=0)  # a shortcut over a checked config is checked


@pytest.mark.parametrize("n", [0, -1, "four"])  # "4" is 4 (OmegaConf converts numeric strings)
def test_num_envs_must_be_positive(no_build, n):
    fails([f"num_envs={n!r}"], num_envs=n)


@pytest.mark.parametrize(
    "n",
    [
        2.5,
        True,
    ],
)
def test_num_envs_must_be_an_integer(no_build, n):
    fails([f"num_envs={n!r}", "Integer"], num_envs=n)


def test_a_missing_key_is_reported_before_building(no_build, env_cfg):
    fails(["c_tau"], edited(env_cfg, "reward.c_tau", delete=True))


def test_spawn_height_must_be_positive(no_build, env_cfg):
    fails(["spawn_height=-1.0"], edited(env_cfg, "spawn_height", -1.0))


def test_a_non_numeric_field_of_view_is_named(no_build, env_cfg):
    fails(["fov_deg='sixty'", "Float"], edited(env_cfg, "sensor.fov_deg", "sixty"))  # "60" is 60.0 (OmegaConf)


@pytest.mark.parametrize(
    "path, value, part",
    [
        ("robot.kp", -1.0, "kp"),
        ("robot.source", "bundle", "bundle"),
        ("robot.nominal_pose", [0.0] * 11, "nominal_pose"),
        ("termination.contact_bodies", ["torso"], "torso"),
        ("sensor.position", [0.3, 0.0], "position"),
    ],
)
def test_robot_and_termination_values_are_checked_before_building(no_build, env_cfg, path, value, part):
    fails([part], edited(env_cfg, path, value))


# --------------------------------------------------------------------- config files


def test_config_dir_is_found_from_the_installed_package():
    root = config_dir()
    assert os.path.isdir(root)
    for rel in ("env/paper.yaml", "make_env.yaml", "robot/anymal_b.yaml", "sensor/fan11.yaml", "terrain/paper.yaml"):
        assert os.path.isfile(os.path.join(root, rel)), rel


def test_config_resolves_from_any_working_directory(tmp_path):
    code = (
        "import os; from sparsevis.config import config_dir; "
        "from sparsevis.envs.factory import default_env_config; "
        "c = default_env_config(); "
        "print(os.path.isfile(os.path.join(config_dir(), 'env', 'paper.yaml')), c['sensor']['n_rays'])"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
        env={**os.environ, "PYTHONPATH": ""},
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["True", "11"]


def test_default_env_config_is_the_yaml_files():
    root = config_dir()
    load = lambda rel: yaml.safe_load(open(os.path.join(root, rel)))  # noqa: E731
    cfg = default_env_config()
    paper = load("env/paper.yaml")
    for key in (
        "num_envs",
        "physics_dt",
        "control_dt",
        "episode_length_s",
        "spawn_height",
        "goal",
        "task",
        "reward",
        "termination",
    ):
        assert cfg[key] == paper[key], key
    assert cfg["robot"] == load("robot/anymal_b.yaml")
    assert cfg["sensor"] == load("sensor/fan11.yaml")
    assert cfg["terrain"] == load("terrain/paper.yaml")
    # Sec. II: 400 Hz physics, 100 Hz control.
    assert (cfg["physics_dt"], cfg["control_dt"]) == (0.0025, 0.01)
