"""Relations between fields (``RELATIONS`` of a schema, sparsevis/schema/rules.py): declared
beside the schema they constrain, checked by the walker of the field rules, refused naming
every key they read with its dotted path and value."""

from __future__ import annotations

import copy
from dataclasses import dataclass, field
from typing import Dict, Optional

import pytest

from sparsevis.schema import ConfigError, Relation, check_rules, checked, is_multiple, ruled


@dataclass
class _Pair:
    low: float = 0.0
    high: float = ruled(1.0, ge=0)

    RELATIONS = (Relation(("low", "high"), lambda low, high: low <= high, "{low} must be <= {high}"),)


@dataclass
class _Outer:
    pair: _Pair = field(default_factory=_Pair)
    named: Dict[str, _Pair] = field(default_factory=dict)
    base: Optional[_Pair] = field(default=None, metadata={"relations": False})
    n: int = 4
    k: int = 2

    RELATIONS = (
        Relation(
            ("n", "k", "pair.high"),
            lambda n, k, high: n % k == 0,
            "{n} must be divisible by {k} ({n.key} / {k.key} = {ratio:g}; {high.key} read too)",
            facts=lambda n, k, high: {"ratio": n / k},
        ),
    )


@pytest.mark.parametrize(
    "cfg, message",
    [
        ({"pair": {"low": 2.0, "high": 1.0}}, "o.pair.low=2.0 must be <= o.pair.high=1.0"),
        ({"named": {"a": {"low": 0.0}, "b": {"low": 3.0}}}, "o.named.b.low=3.0 must be <= o.named.b.high=1.0"),
        ({"n": 5}, "o.n=5 must be divisible by o.k=2 (o.n / o.k = 2.5; o.pair.high read too)"),
        # the nested (local) relation first, then the outer one
        ({"n": 5, "pair": {"low": 2.0, "high": 1.0}}, "o.pair.low=2.0 must be <= o.pair.high=1.0"),
    ],
)
def test_a_relation_is_refused_naming_each_key_with_its_dotted_path_and_value(cfg, message):
    with pytest.raises(ConfigError) as err:
        checked(_Outer, cfg, "o")
    assert str(err.value) == message


def test_field_rules_come_first_and_a_relation_reads_only_values_in_their_ranges():
    with pytest.raises(ConfigError, match=r"^o\.pair\.high=-1\.0 must be >= 0$"):
        checked(_Outer, {"pair": {"low": 2.0, "high": -1.0}}, "o")


def test_a_relation_holds_of_whole_configs_only():
    check_rules(_Pair, {"low": 5.0})  # a partial check (one field) does not read the others
    check_rules(_Outer, {"n": 5, "k": 2})  # pair.high absent
    # a base merged into others (metadata relations=False): its relations hold of those
    assert checked(_Outer, {"base": {"low": 3.0}})["base"]["low"] == 3.0
    with pytest.raises(ConfigError, match="must be <="):
        checked(_Outer, {"pair": {"low": 3.0}})


def test_a_relation_needs_distinct_names_for_its_keys():
    with pytest.raises(AssertionError, match="distinct"):
        Relation(("a.x", "b.x"), lambda a, b: True, "{x}")


def test_is_multiple_allows_float_round_off_only():
    assert is_multiple(0.01, 0.0025) and is_multiple(0.03, 0.01) and is_multiple(0.02, 0.02)
    assert not is_multiple(0.011, 0.0025) and not is_multiple(0.015, 0.01)


# ------------------------------------------------------------ the relations of conf/'s schemas
@pytest.fixture(scope="module")
def env_cfg():
    from sparsevis.envs.factory import default_env_config

    return default_env_config()


def _set(cfg: dict, path: str, value) -> dict:
    cfg = copy.deepcopy(cfg)
    *parents, leaf = path.split(".")
    node = cfg
    for part in parents:
        node = node[part]
    node[leaf] = value
    return cfg


@pytest.mark.parametrize(
    "path, value, message",
    [
        ("control_dt", 0.011, "env.control_dt=0.011 must be a multiple of env.physics_dt=0.0025"),
        ("runaway.min_height", 25.0, "env.runaway.min_height=25.0 must be below env.runaway.max_height=20.0"),
        ("runaway.max_height", -1.0, "env.runaway.min_height=-1.0 must be below env.runaway.max_height=-1.0"),
        (
            "reward.c_collision",
            -0.5,
            "env.reward.c_collision=-0.5 with no env.reward.collision_bodies counts nothing; list the "
            "bodies (e.g. +contacts=legged_gym)",
        ),
        (
            "task.terrain",
            "lava",
            "env.task.terrain='lava' must be one of ['flat', 'step', 'ramp', 'stairs', 'barriers', "
            "'ditches', 'alternating_stairs']",
        ),
    ],
)
def test_an_env_relation_is_refused_by_the_env_config_check(env_cfg, path, value, message):
    from sparsevis.envs.factory import validate_env_config

    with pytest.raises(ValueError) as err:
        validate_env_config(_set(env_cfg, path, value))
    assert str(err.value) == message


LEVELS = {"n_levels": 4, "start_level": 0, "promote_distance": 1.0, "params": {"stairs": {"riser": [0.02, 0.2]}}}
LEGGED_GYM = {"rule": "legged_gym", "n_levels": 4, "params": {"stairs": {"riser": [0.02, 0.2]}}}


@pytest.mark.parametrize(
    "levels, message",
    [
        ({**LEVELS, "start_level": -1}, "env.terrain_levels.start_level=-1 must be an integer in [0, 3]"),
        ({**LEGGED_GYM, "max_init_level": 4}, "env.terrain_levels.max_init_level=4 must be an integer in [0, 3]"),
        (
            {**LEVELS, "params": {}},
            "env.terrain_levels.params={} must map terrain kinds to {parameter: [easiest, hardest]}",
        ),
        (
            {**LEGGED_GYM, "params": {"stairs": {"riser": [0.02, 0.2]}, "step": {"height": [-0.1, 0.2]}}},
            "env.terrain_levels.params.step.height=[-0.1, 0.2] must be an [easiest, hardest] pair with "
            "0 <= easiest <= hardest",
        ),
        (
            {**LEVELS, "params": {"stairs": {"riser": [0.02, 0.1, 0.2]}}},
            "env.terrain_levels.params.stairs.riser=[0.02, 0.1, 0.2] must be an [easiest, hardest] pair with "
            "0 <= easiest <= hardest",
        ),
    ],
)
def test_a_terrain_levels_relation_is_refused(env_cfg, levels, message):
    from sparsevis.schema import EnvConfig, check_rules

    with pytest.raises(ValueError) as err:
        check_rules(EnvConfig, {"terrain": env_cfg["terrain"], "terrain_levels": levels}, "env")
    assert str(err.value) == message


@pytest.mark.parametrize(
    "overrides, message",
    [
        (
            ["collector.workers=2"],
            "collector.workers=2 with env.backend=warp: the Warp env steps all env.num_envs worlds in one "
            "process; allowed: 1 or auto (= 1)",
        ),
        (
            ["collector.backend=ray"],
            "collector.backend='ray' with env.backend=warp: the Warp env steps every world in this process "
            "on its device; allowed: local",
        ),
        (
            ["+critic=privileged"],
            "env.privileged_obs=true (the asymmetric critic, +critic=privileged) is not implemented on "
            "env.backend=warp; allowed there: false",
        ),
        (
            ["+base_height=sinking"],
            "env.reward.c_base_height=-20.0 (+base_height=sinking) is not implemented on env.backend=warp; "
            "allowed there: 0",
        ),
    ],
)
def test_what_the_warp_backend_cannot_do_is_a_relation_of_the_train_schema(overrides, message):
    from sparsevis.config import compose

    with pytest.raises(ConfigError) as err:
        compose("train", ["env.backend=warp", "env.num_envs=4", *overrides])
    assert str(err.value) == message
    compose("train", ["env.num_envs=4", *overrides])  # the CPU env does all of it
