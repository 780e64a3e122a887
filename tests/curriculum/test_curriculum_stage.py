"""Stage and CommandRange validate their numbers and say which one is wrong."""

from __future__ import annotations

import pickle

import pytest

from sparsevis.curriculum import TERRAIN_KINDS, CommandRange, Stage

OBST = CommandRange(vx=(0.15, 0.7))
FLAT = CommandRange(vx=(0.0, 0.7), zero_below=0.15)


def make(**kw):
    args = dict(
        name="s",
        terrain_probs={"flat": 0.5, "stairs": 0.5},
        commands={"flat": FLAT, "stairs": OBST},
    )
    args.update(kw)
    return Stage(**args)


def test_terrain_kinds_are_the_papers_seven():
    assert set(TERRAIN_KINDS) == {"flat", "step", "ramp", "stairs", "barriers", "ditches", "alternating_stairs"}


def test_command_range_coerces_lists_to_float_tuples():
    r = CommandRange(vx=[0, 1], vy=[-0.3, 0], zero_below=0)
    assert r.vx == (0.0, 1.0) and r.vy == (-0.3, 0.0) and r.zero_below == 0.0
    assert all(type(v) is float for v in (*r.vx, *r.vy, r.zero_below))
    assert CommandRange().vx == (0.0, 0.0) and CommandRange().vy == (0.0, 0.0)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(vx=(0.7, 0.15)), r"lo=0\.7 > hi=0\.15"),
        (dict(vy=(0.3, -0.3)), r"CommandRange\.vy.*lo=0\.3 > hi=-0\.3"),
        (dict(vx=(0.1, 0.2, 0.3)), r"pair.*\(0\.1, 0\.2, 0\.3\)"),
        (dict(vx=0.5), r"pair.*0\.5"),
        (dict(vx="0,1"), r"pair.*'0,1'"),
        (dict(vx=(0.0, "a")), r"real number.*'a'"),
        (dict(vx=(0.0, float("inf"))), r"finite.*inf"),
        (dict(zero_below=-0.1), r"zero_below.*-0\.1"),
        (dict(zero_below=True), r"zero_below.*True"),
    ],
)
def test_command_range_rejects_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CommandRange(**kwargs)


def test_stage_accepts_mappings_for_commands_and_normalises_order():
    s = make(
        terrain_probs={"stairs": 0.5, "flat": 0.5},
        commands={"stairs": {"vx": [0.15, 0.7]}, "flat": {"vx": [0, 0.7], "zero_below": 0.15}},
    )
    assert list(s.terrain_probs) == ["flat", "stairs"]  # canonical TERRAIN_KINDS order
    assert s.commands["stairs"] == OBST and s.commands["flat"] == FLAT
    assert s == make()
    assert hash(s) == hash(make())
    assert s.terrains == ("flat", "stairs")


def test_stage_is_read_only_and_picklable():
    s = make(max_frames=10)
    with pytest.raises(TypeError):
        s.terrain_probs["flat"] = 1.0  # type: ignore[index]
    with pytest.raises(AttributeError):
        s.name = "other"  # type: ignore[misc]
    assert pickle.loads(pickle.dumps(s)) == s


def test_zero_probability_kinds_need_no_command_and_are_not_terrains():
    s = make(terrain_probs={"flat": 1.0, "stairs": 0.0}, commands={"flat": FLAT})
    assert s.terrains == ("flat",)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (
            dict(terrain_probs={"flat": 1.1, "stairs": -0.1}),
            r"^stages\.s\.terrain_probs\.stairs=-0\.1 must be a finite number >= 0",
        ),
        (
            dict(terrain_probs={"flat": 0.5, "stairs": 0.4}),
            r"^stages\.s\.terrain_probs=\{.*\} must sum to 1, got sum 0\.9",
        ),
        (
            dict(terrain_probs={"flat": 0.5, "stair": 0.5}),
            r"\.terrain_probs=.*unknown terrain\(s\) \['stair'\]; allowed: flat, step",
        ),
        (dict(terrain_probs={}), r"^stages\.s\.terrain_probs=\{\} must be a non-empty mapping"),
        (
            dict(terrain_probs=[("flat", 1.0)]),
            r"^stages\.s\.terrain_probs=\[\('flat', 1\.0\)\] must be a non-empty mapping",
        ),
        (
            dict(terrain_probs={"flat": "x", "stairs": 0.5}),
            r"^stages\.s\.terrain_probs\.flat='x' must be a finite number",
        ),
        (dict(terrain_probs={"flat": float("nan"), "stairs": 0.5}), r"terrain_probs\.flat=nan must be a finite number"),
        (dict(commands={"flat": FLAT, "stairz": OBST}), r"^stages\.s\.commands=.*unknown terrain\(s\) \['stairz'\]"),
        (dict(commands=[FLAT]), r"^stages\.s\.commands=\[CommandRange.*must be a mapping terrain -> command range"),
        (dict(commands={"flat": FLAT}), r"stages\.s\.commands has no command range for terrain\(s\) \['stairs'\]"),
        (dict(commands={"flat": FLAT, "stairs": (0.15, 0.7)}), r"^stages\.s\.commands\.stairs=\(0\.15, 0\.7\) must be"),
        (
            dict(commands={"flat": FLAT, "stairs": {"vx": [0.15, 0.7], "vz": [0, 1]}}),
            r"^stages\.s\.commands\.stairs=\{.*\} has unknown key\(s\) \['vz'\]; allowed: vx, vy, zero_below",
        ),
        (dict(commands={"flat": FLAT, "stairs": {"vx": [0.7, 0.15]}}), r"^stages\.s\.commands\.stairs: .*lo=0\.7"),
        (dict(max_frames=0), r"^stages\.s\.max_frames=0 must be an integer >= 1$"),
        (dict(max_frames=-5), r"max_frames=-5 must be an integer >= 1"),
        (dict(max_frames=1.5), r"max_frames=1\.5 must be an integer >= 1"),
        (dict(max_frames="100"), r"max_frames='100' must be an integer >= 1"),
        (dict(max_frames=True), r"max_frames=True must be an integer >= 1"),
        (dict(max_frames=float("inf")), r"max_frames=inf must be a finite number"),  # inf/nan first, whatever the rule
        (dict(end_on_noise=False), r"^stages\.s\.end_on_noise=False needs max_frames .*max_frames=None"),
        (dict(end_on_noise="yes", max_frames=5), r"^stages\.s\.end_on_noise='yes' must be a bool$"),
        (dict(end_on_noise=1, max_frames=5), r"end_on_noise=1 must be a bool"),
        (dict(name=""), r"^Stage\.name='' must be a non-empty string"),
        (dict(name=None), r"^Stage\.name=None must be a non-empty string"),
    ],
)
def test_stage_rejects_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        make(**kwargs)


def test_stage_probabilities_within_tolerance_and_integral_float_budget():
    s = make(terrain_probs={"flat": 0.1 + 0.2, "stairs": 0.7 + 1e-7}, max_frames=1e9)
    assert s.max_frames == 1_000_000_000 and type(s.max_frames) is int


def test_command_range_lookup_names_the_missing_terrain():
    with pytest.raises(ValueError, match=r"no command range for terrain 'ramp'"):
        make().command_range("ramp")
