"""Facts about the terrain kinds as typed data (sparsevis/schema/terrain.py): each kind's
dataclass refuses a value outside a field's rule with its key, the value and what is allowed,
draws the episode's values in the generator's order, and its worst case bounds every course
it generates; the same dataclasses are the Hydra schema of ``env.terrain``."""

from __future__ import annotations

import copy
import dataclasses
import math

import numpy as np
import pytest
from omegaconf import OmegaConf

from sparsevis.config import compose
from sparsevis.envs import terrain as T
from sparsevis.schema import ConfigError
from sparsevis.schema.terrain import KINDS, TerrainConfig


def _bad_value(rule):
    """One value just outside ``rule`` (a schema field's rule)."""
    if rule.choices is not None:
        return "maybe"
    if rule.integer:
        return rule.ge - 1
    low = rule.gt if rule.gt is not None else rule.ge - 0.1
    if rule.span:
        return [low + 0.2, low + 0.1]  # high < low
    return [low, 0.3] if rule.each else low


def _ruled_fields():
    for kind, schema in KINDS.items():
        for f in dataclasses.fields(schema):
            yield pytest.param(kind, f.name, f.metadata["rule"], id=f"{kind}.{f.name}")
    for f in dataclasses.fields(TerrainConfig):
        if f.name not in KINDS:
            yield pytest.param(None, f.name, f.metadata["rule"], id=f.name)


@pytest.mark.parametrize("kind, name, rule", _ruled_fields())
def test_a_value_outside_each_rule_is_refused_naming_key_value_and_rule(kind, name, rule):
    bad = _bad_value(rule)
    assert not rule.allows(bad)
    cfg = copy.deepcopy(T.DEFAULT_CONFIG)
    (cfg[kind] if kind else cfg)[name] = bad
    key = f"env.terrain.{kind}.{name}" if kind else f"env.terrain.{name}"
    expected = f"{key}={bad!r} must be {rule.describe()}"
    for check in (T.validate_terrain_config, T.terrain_config):
        with pytest.raises(ConfigError) as err:
            check(cfg)
        assert str(err.value) == expected
    if kind:  # the generator of the kind refuses it too, with the same words
        with pytest.raises(ConfigError) as err:
            T.generate_terrain_from_config(kind, np.random.default_rng(0), cfg)
        assert str(err.value) == expected


def test_every_parameter_has_a_rule_with_its_unit():
    for schema in (*KINDS.values(), TerrainConfig):
        for f in dataclasses.fields(schema):
            if f.name in KINDS:
                continue
            rule = f.metadata.get("rule")
            assert rule is not None, f"{schema.__name__}.{f.name}"
            numeric = rule.choices is None and not rule.integer and f.name != "friction"
            assert not numeric or rule.unit in ("m", "deg"), f"{schema.__name__}.{f.name}"


def _configs():
    """The paper's config, one with shuffled orders and single-step stairs, and random
    narrowings of each range within its rule (as terrain levels narrow them)."""
    paper = copy.deepcopy(T.DEFAULT_CONFIG)
    yield "paper", paper
    edge = copy.deepcopy(paper)
    edge["barriers"]["shuffle"] = edge["ditches"]["shuffle"] = True
    edge["stairs"]["n_steps"] = edge["alternating_stairs"]["n_steps"] = 1
    edge["ramp"]["plateau_length"] = 0.0
    yield "edge", edge
    rng = np.random.default_rng(15)
    for i in range(4):
        cfg = copy.deepcopy(paper)
        for kind, key, (low, high) in (
            ("step", "height", (0.02, 0.5)),
            ("ramp", "slope_deg", (1.0, 30.0)),
            ("stairs", "riser", (0.02, 0.5)),
            ("alternating_stairs", "riser", (0.02, 0.5)),
            ("alternating_stairs", "tread", (0.1, 0.8)),
        ):
            cfg[kind][key] = sorted(float(v) for v in rng.uniform(low, high, size=2))
        cfg["stairs"]["n_steps"] = cfg["alternating_stairs"]["n_steps"] = int(rng.integers(1, 7))
        yield f"random{i}", cfg


@pytest.mark.parametrize("name, cfg", list(_configs()), ids=[name for name, _ in _configs()])
def test_the_worst_case_of_each_kind_bounds_its_courses(name, cfg):
    typed = T.terrain_config(cfg)
    for kind in T.TERRAIN_KINDS:
        n_boxes, length = getattr(typed, kind).worst_case()
        counts = set()
        for seed in range(40):
            spec = T.generate_terrain_from_config(kind, np.random.default_rng(seed), cfg)
            counts.add(len(spec.boxes))
            assert len(spec.boxes) <= n_boxes, (kind, seed)
            if spec.boxes:
                first, last = spec.obstacle_x_range
                assert first == pytest.approx(spec.start_x, abs=1e-12)
                assert last - first <= length + 1e-9, (kind, seed)
                assert spec.goals["end"] == pytest.approx(last + typed.goal_margin)
        assert counts == {n_boxes}, kind  # the worst number of boxes is the number used
        if kind in ("step", "stairs", "barriers", "ditches"):  # fixed lengths: the worst case is met
            assert last - first == pytest.approx(length, abs=1e-9), kind


def test_sample_draws_what_the_generator_uses_after_start_x():
    for kind, schema in KINDS.items():
        block = schema()
        spec = T.generate_terrain(kind, np.random.default_rng(5), block)
        rng = np.random.default_rng(5)
        assert spec.start_x == float(rng.uniform(1.0, 2.0))
        drawn = block.sample(rng)
        for key in ("height", "slope_deg", "riser"):
            if key in drawn:
                assert spec.params[key] == drawn[key], kind
        if kind == "alternating_stairs":
            treads = [t for block_treads in drawn["treads"] for t in block_treads]
            assert (spec.params["tread_min"], spec.params["tread_max"]) == (min(treads), max(treads))


def test_typed_mapping_and_composed_configs_draw_the_same_course():
    cfg = copy.deepcopy(T.DEFAULT_CONFIG)
    composed = compose("make_env").env.terrain
    assert OmegaConf.get_type(composed) is TerrainConfig
    as_object = OmegaConf.to_object(composed)
    assert as_object == T.terrain_config(cfg)
    for kind in T.TERRAIN_KINDS:
        specs = [
            T.generate_terrain_from_config(kind, np.random.default_rng(9), source)
            for source in (cfg, T.terrain_config(cfg), composed, as_object)
        ]
        assert all(spec == specs[0] for spec in specs[1:]), kind
        block = T.kind_config(kind, cfg[kind])
        assert T.generate_terrain(kind, np.random.default_rng(9), block) == specs[0]


def test_composition_holds_terrain_values_to_the_kinds_rules():
    with pytest.raises(ConfigError) as err:
        compose("make_env", ["env.terrain.stairs.riser=[0.2,0.1]"])
    assert str(err.value).startswith("env.terrain.stairs.riser=[0.2, 0.1] must be a number or a [low, high] pair")


def test_a_typo_in_a_kind_block_names_the_close_key():
    with pytest.raises(ConfigError, match=r"^env\.terrain\.ramp: unknown key 'slope' \(did you mean 'slope_deg'\?\)"):
        T.kind_config("ramp", {"slope": 5.0})
    with pytest.raises(ValueError, match=r"^unknown terrain kind 'lava'; allowed kinds: flat, step"):
        T.kind_config("lava", {})


@pytest.mark.parametrize(
    "where, value, message",
    [
        (("barriers", "sizes"), [], r"^env\.terrain\.barriers\.sizes=\[\] must be a list of numbers \(at least 1\)"),
        (("stairs", "landing_length"), None, r"^env\.terrain\.stairs\.landing_length=None must be > 0 m$"),
        (("stairs", "n_steps"), True, r"^env\.terrain\.stairs\.n_steps=True must be an integer >= 1$"),
        (("step", "platform_length"), "2.0", r"^env\.terrain\.step\.platform_length='2\.0' must be > 0 m$"),
        (("half_width",), math.inf, r"^env\.terrain\.half_width=inf must be a finite number"),
        (("step",), [0.1], r"^env\.terrain\.step=\[0\.1\] must be a mapping of StepTerrain keys$"),
        (("ground_size",), [50.0, 1.0], r"^env\.terrain\.ground_size: y half-size 1\.0 m is narrower"),
    ],
)
def test_what_the_hand_parser_refused_is_still_refused(where, value, message):
    cfg = copy.deepcopy(T.DEFAULT_CONFIG)
    node = cfg
    for key in where[:-1]:
        node = node[key]
    node[where[-1]] = value
    with pytest.raises(ValueError, match=message):
        T.validate_terrain_config(cfg)
