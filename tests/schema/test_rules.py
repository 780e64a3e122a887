"""Field rules (sparsevis/schema/rules.py): a range declared beside a schema field is what
composition, saved configs and make_env dicts are all checked against."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

import pytest

from sparsevis.config import compose
from sparsevis.schema import ConfigError, EnvConfig, Rule, check_rules, checked, ruled


@pytest.mark.parametrize(
    "rule, good, bad, words",
    [
        (Rule(gt=0), [1e-9, 3.0], [0.0, -1.0, "a", True], "> 0"),
        (Rule(ge=1, integer=True), [1, 7], [0, -3, 2.5, True], "an integer >= 1"),
        (Rule(ge=1, integral=True), [1, 7, 1e9, 2.0], [0, 2.5, True, math.inf, math.nan, "3"], "an integer >= 1"),
        (Rule(gt=0, le=1), [1.0, 0.5], [0.0, 1.0001], "in (0, 1]"),
        (Rule(gt=0, le=math.pi, unit="rad"), [math.pi], [3.2], "in (0, pi] rad"),
        (Rule(choices=("end", "first_block")), ["end"], ["End", None], "one of ['end', 'first_block']"),
        (Rule(length=3), [[0.3, 0.0, 0.05]], [[0.3, 0.0], 1.0], "a list of 3 numbers"),
        (Rule(each=True, ge=1), [[1, 11], []], [[0, 3]], "each >= 1"),
        (Rule(span=True, gt=0), [0.2, [0.1, 0.2], [0.1, 0.1]], [[0.2, 0.1], [0.0, 0.1], [0.1]], "low <= high"),
        (Rule(each=True, gt=0, min_length=1), [[0.1], (0.1, 0.2)], [[], [0.0], 0.1], "(at least 1), each > 0"),
    ],
)
def test_a_rule_allows_its_range_and_words_it(rule, good, bad, words):
    assert all(rule.allows(v) for v in good)
    assert not any(rule.allows(v) for v in bad)
    assert words in rule.describe()


@dataclass
class _Leaf:
    k: float = ruled(1.0, gt=0)


@dataclass
class _Root:
    leaf: _Leaf = field(default_factory=_Leaf)
    named: Dict[str, _Leaf] = field(default_factory=dict)
    maybe: Optional[_Leaf] = None
    n: int = ruled(2, ge=2, integer=True)
    xs: List[float] = field(default_factory=list)


@pytest.mark.parametrize(
    "cfg, message",
    [
        ({"leaf": {"k": -1.0}}, "r.leaf.k=-1.0 must be > 0"),
        ({"named": {"a": {"k": 1.0}, "b": {"k": 0.0}}}, "r.named.b.k=0.0 must be > 0"),
        ({"maybe": {"k": -2.0}}, "r.maybe.k=-2.0 must be > 0"),
        ({"n": 1}, "r.n=1 must be an integer >= 2"),
    ],
)
def test_checked_walks_nested_schemas_and_names_the_dotted_key(cfg, message):
    with pytest.raises(ConfigError) as err:
        checked(_Root, cfg, "r")
    assert str(err.value) == message
    assert checked(_Root, {"named": {"a": {"k": 2.0}}}, "r")["named"]["a"]["k"] == 2.0


@dataclass
class _Nullable:
    span: Any = ruled(span=True)
    maybe: Optional[float] = ruled(None, gt=0)


def test_none_is_held_to_the_rule_unless_the_field_is_optional():
    check_rules(_Nullable, {"maybe": None, "span": 1.0})
    with pytest.raises(ConfigError, match=r"^n\.span=None must be a number or a \[low, high\] pair"):
        check_rules(_Nullable, {"span": None}, "n")


@pytest.mark.parametrize(
    "override, message",
    [
        ("algo.gamma=1.5", "algo.gamma=1.5 must be in (0, 1]"),
        ("algo.epochs=0", "algo.epochs=0 must be an integer >= 1"),
        ("env.control_dt=0", "env.control_dt=0.0 must be > 0 s"),
        ("env.robot.foot_condim=2", "env.robot.foot_condim=2 must be one of [1, 3, 4, 6]"),
        ("env.sensor.fov_deg=90", "env.sensor.fov_deg=90.0 must be in (0, 90) degrees"),
        ("env.task.vx=[0.7,0.1]", "env.task.vx=[0.7, 0.1] must be a number or a [low, high] pair with low <= high"),
        ("env.backend=jax", "env.backend='jax' must be one of ['mujoco', 'warp']"),
        ("snapshot_every=0", "snapshot_every=0 must be an integer >= 1"),
        ("seed=-1", "seed=-1 must be an integer in [0, 2147483648)"),
    ],
)
def test_composition_refuses_a_value_outside_its_fields_rule(override, message):
    with pytest.raises(ConfigError) as err:
        compose("train", [override])
    assert str(err.value) == message


def test_a_saved_env_dict_is_held_to_the_same_rules():
    """The rule lives in one place: a dict handed to the schema (make_env, an old saved
    config) is refused with the message composition gives."""
    from sparsevis.config import to_container

    env = to_container(compose("train")["env"])
    env["robot"]["kp"] = -5.0
    with pytest.raises(ConfigError, match=r"^env\.robot\.kp=-5\.0 must be > 0$"):
        checked(EnvConfig, env, "env")


@dataclass
class _Typed:
    name: str = "x"
    count: int = 1
    gain: float = 1.0
    extra: Any = None


def test_the_finite_rule_checks_only_numbers_anywhere_in_a_config():
    """check_finite, which the walker runs first (check_rules) and checked() on each raw layer."""
    from sparsevis.schema import check_finite

    check_finite({"a": None, "b": "inf", "c": True, "d": [1, 2.5], "e": {"f": -3}})
    with pytest.raises(ConfigError, match=r"^x\.a\[1\]=inf must be a finite number"):
        check_finite({"a": [0.0, math.inf], "c": math.nan}, "x")
    with pytest.raises(ConfigError, match=r"^x\.extra\.deep\[0\]=nan must be a finite number"):
        check_rules(_Typed, {"extra": {"deep": [math.nan]}}, "x")  # an Any field: no rule, still finite


@pytest.mark.parametrize("key", ["name", "count", "gain", "extra"])
def test_checked_refuses_an_inf_as_given_whatever_its_fields_type(key):
    # before the merge: a str key would take it as "inf", an int key refuse it as no integer
    with pytest.raises(ConfigError) as err:
        checked(_Typed, {key: math.inf}, "x")
    assert str(err.value) == f"x.{key}=inf must be a finite number (no config key takes inf or nan)"
