"""Stage advancement: the noise floor (or a frame budget) ends a stage; state survives resume."""

from __future__ import annotations

import json
import math
import pickle

import numpy as np
import pytest

from sparsevis.curriculum import CommandRange, Curriculum, Stage, StageRecord, StageSampler

PAPER_ORDER = ["warmup", "alpha", "beta", "gamma", "delta"]
FLAT = {"flat": CommandRange(vx=(0.0, 0.7), zero_below=0.15)}


def flat_stage(name, **kw):
    return Stage(name=name, terrain_probs={"flat": 1.0}, commands=FLAT, **kw)


def test_stage_ends_exactly_when_noise_reaches_the_floor(paper_curriculum):
    cur = paper_curriculum()
    ended = [cur.observe(n, 1000) for n in (0.5, 0.4, 0.25, 0.2)]
    assert ended == [False, False, False, True]
    assert cur.stage_ended and not cur.finished
    assert cur.history == (StageRecord("warmup", 4000, 4000, 0.2, "noise"),)
    assert cur.current_stage.name == "warmup"  # until advance()
    assert cur.advance() is True
    assert cur.current_stage.name == "alpha" and cur.frames_in_stage == 0


def test_float32_floor_counts_as_reached_and_a_hair_above_does_not(paper_curriculum):
    # raisimGymTorch clamps each std at 0.2; their float32 mean is 0.2 + ~3e-9, not 0.2
    std = np.full(12, 0.2, dtype=np.float32)
    noise = float(std.mean())
    assert noise != 0.2
    assert paper_curriculum().observe(noise, 1)
    assert not paper_curriculum().observe(0.2 + 1e-4, 1)
    assert not paper_curriculum().observe(0.21, 1)
    assert paper_curriculum().observe(0.19, 1)  # an unclamped std below the floor also ends it


def test_switches_carry_through_all_five_stages(paper_curriculum):
    cur = paper_curriculum()
    sequences = {  # per stage: noise after each update; the last reaches the floor
        "warmup": [1.0, 0.6, 0.3, 0.2],
        "alpha": [0.35, 0.3, 0.2],
        "beta": [0.5, 0.21, 0.2000001, 0.3, 0.2],  # 0.2000001 is within the tolerance
        "gamma": [0.2],
        "delta": [0.9, 0.8, 0.7, 0.6, 0.5, 0.2],
    }
    expect_ends = {"beta": 3}  # beta ends at its 3rd update, not its last
    total = 0
    for name in PAPER_ORDER:
        assert cur.current_stage.name == name
        assert cur.current_sampler().stage is cur.current_stage
        seq = sequences[name]
        stop = expect_ends.get(name, len(seq))
        for i, noise in enumerate(seq[:stop], start=1):
            assert cur.observe(noise, 500) is (i == stop), (name, i)
        total += 500 * stop
        assert cur.history[-1] == StageRecord(name, 500 * stop, total, seq[stop - 1], "noise")
        more = cur.advance()
        assert more is (name != "delta")
    assert cur.finished
    assert [r.stage for r in cur.history] == PAPER_ORDER
    assert cur.total_frames == total
    assert cur.advance() is False  # idempotent at the end
    with pytest.raises(RuntimeError, match="finished"):
        cur.current_stage
    with pytest.raises(RuntimeError, match="finished"):
        cur.current_sampler()
    with pytest.raises(RuntimeError, match="finished"):
        cur.observe(0.2, 1)


def test_sampler_follows_the_stage(paper_curriculum):
    cur = paper_curriculum()
    rng = np.random.default_rng(0)
    assert {cur.current_sampler().sample(rng).terrain for _ in range(200)} == {"flat"}
    assert cur.current_sampler() is cur.current_sampler()  # cached per stage
    cur.observe(0.2, 1)
    cur.advance()
    kinds = {cur.current_sampler().sample(rng).terrain for _ in range(400)}
    assert kinds == {"flat", "step", "ramp", "stairs"}
    assert isinstance(cur.current_sampler(), StageSampler)


def test_uniform_stage_ignores_noise_and_ends_on_its_budget(compose_cfg):
    from sparsevis.curriculum import curriculum_from_config

    root = compose_cfg("uniform", ["curriculum.stages.uniform.max_frames=1000"])
    cur = curriculum_from_config(root.curriculum)
    assert [cur.observe(0.2, 400), cur.observe(0.2, 400), cur.observe(0.2, 300)] == [False, False, True]
    assert cur.history == (StageRecord("uniform", 1100, 1100, 0.2, "max_frames"),)
    assert cur.advance() is False and cur.finished


def test_max_frames_also_ends_a_noise_stage():
    cur = Curriculum([flat_stage("a", max_frames=500), flat_stage("b")])
    assert cur.observe(0.5, 499) is False
    assert cur.observe(0.5, 1) is True
    assert cur.history[-1].reason == "max_frames" and cur.history[-1].frames == 500
    cur.advance()
    assert cur.observe(0.5, 10**9) is False  # b has no budget: only noise ends it


def test_noise_wins_when_both_criteria_hold():
    cur = Curriculum([flat_stage("a", max_frames=10)])
    assert cur.observe(0.2, 10)
    assert cur.history[-1].reason == "noise"


def test_observe_after_the_end_needs_advance(paper_curriculum):
    cur = paper_curriculum()
    cur.observe(0.2, 10)
    with pytest.raises(RuntimeError, match="'warmup' has already ended; call advance"):
        cur.observe(0.2, 10)


def test_manual_advance_is_recorded(paper_curriculum):
    cur = paper_curriculum()
    cur.observe(0.7, 300)
    assert cur.advance()
    assert cur.history == (StageRecord("warmup", 300, 300, 0.7, "manual"),)


def test_start_at_and_alone(paper_curriculum):
    cur = paper_curriculum()
    cur.start_at("gamma")
    assert cur.current_stage.name == "gamma" and cur.index == 3
    cur.observe(0.2, 5)
    assert cur.advance() and cur.current_stage.name == "delta"

    cur = paper_curriculum()
    cur.start_at("beta", alone=True)
    cur.observe(0.2, 5)
    assert cur.advance() is False and cur.finished
    assert [r.stage for r in cur.history] == ["beta"]

    with pytest.raises(ValueError, match=r"unknown stage 'zeta'; stages are: warmup, alpha, beta, gamma, delta"):
        paper_curriculum().start_at("zeta")


def test_constructor_start_and_stop_after():
    stages = [flat_stage(n) for n in "abc"]
    cur = Curriculum(stages, start="b", stop_after="b")
    assert cur.current_stage.name == "b"
    cur.observe(0.1, 1)
    assert not cur.advance()
    with pytest.raises(ValueError, match="comes after stop_after='a'"):
        Curriculum(stages, start="c", stop_after="a")
    with pytest.raises(ValueError, match="unknown stage 'z'"):
        Curriculum(stages, stop_after="z")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(stages=[]), r"^curriculum\.order=\[\] must be a non-empty list of stage names$"),
        (dict(stages=[flat_stage("a"), flat_stage("a")]), r"^curriculum\.order=\['a', 'a'\] must name each stage once"),
        (dict(stages=[{"name": "a"}]), r"Stage objects, got \{'name': 'a'\}"),
        (dict(min_policy_noise=-0.2), r"min_policy_noise.*-0\.2"),
        (dict(min_policy_noise=float("nan")), r"min_policy_noise.*nan"),
        (dict(noise_tol=-1e-3), r"noise_tol.*-0\.001"),
    ],
)
def test_bad_curriculum_arguments(kwargs, match):
    args = dict(stages=[flat_stage("a")])
    args.update(kwargs)
    with pytest.raises(ValueError, match=match):
        Curriculum(args.pop("stages"), **args)


@pytest.mark.parametrize(
    "noise, frames, match",
    [
        (float("nan"), 1, r"policy_noise.*nan"),
        (-0.1, 1, r"policy_noise.*-0\.1"),
        ("0.2", 1, r"policy_noise.*'0\.2'"),
        (0.3, -5, r"^observe\.frames=-5 must be an integer >= 0$"),
        (0.3, 2.5, r"^observe\.frames=2\.5 must be an integer >= 0$"),
        (0.3, True, r"^observe\.frames=True must be an integer >= 0$"),
    ],
)
def test_bad_observations_raise_naming_the_value(paper_curriculum, noise, frames, match):
    cur = paper_curriculum()
    with pytest.raises(ValueError, match=match):
        cur.observe(noise, frames)
    assert cur.frames_in_stage == 0  # nothing counted


# ---------------------------------------------------------------- checkpoint and resume
def events():
    """A fixed training script: (noise, frames) per update over the whole curriculum."""
    rng = np.random.default_rng(42)
    out = []
    for n_updates in (7, 4, 9, 3, 6):
        noise = np.linspace(0.9, 0.21, n_updates - 1).tolist() + [0.2]
        out += [(float(x), int(f)) for x, f in zip(noise, rng.integers(1, 5000, n_updates))]
    return out


def run(cur, script):
    trace = []
    for noise, frames in script:
        ended = cur.observe(noise, frames)
        trace.append((cur.current_stage.name, ended, cur.frames_in_stage))
        if ended:
            cur.advance()
            if cur.finished:
                break
    return trace


@pytest.mark.parametrize("split", [0, 3, 7, 8, 15, 28])
def test_state_dict_round_trip_resumes_identically(paper_curriculum, split):
    script = events()
    reference = paper_curriculum()
    ref_trace = run(reference, script)
    assert reference.finished and len(reference.history) == 5

    first = paper_curriculum()
    trace = run(first, script[:split])
    state = json.loads(json.dumps(first.state_dict()))  # plain python types only
    resumed = paper_curriculum()
    resumed.load_state_dict(state)
    assert resumed.state_dict() == first.state_dict()
    trace += run(resumed, script[split:])
    assert trace == ref_trace
    assert resumed.state_dict() == reference.state_dict()
    assert resumed.history == reference.history


def test_state_dict_mid_stage_content(paper_curriculum):
    cur = paper_curriculum()
    cur.observe(0.2, 100)
    cur.advance()
    cur.observe(0.5, 70)
    state = cur.state_dict()
    assert state["stage"] == "alpha" and state["index"] == 1
    assert state["frames_in_stage"] == 70 and state["total_frames"] == 170
    assert state["last_noise"] == 0.5 and not state["stage_ended"] and not state["finished"]
    assert state["history"] == [
        {"stage": "warmup", "frames": 100, "total_frames": 100, "noise": 0.2, "reason": "noise"}
    ]


def test_a_pending_switch_survives_resume(paper_curriculum):
    # checkpoint taken between observe() -> True and advance()
    cur = paper_curriculum()
    cur.observe(0.2, 100)
    resumed = paper_curriculum()
    resumed.load_state_dict(cur.state_dict())
    assert resumed.stage_ended
    with pytest.raises(RuntimeError, match="call advance"):
        resumed.observe(0.3, 1)
    assert resumed.advance() and resumed.current_stage.name == "alpha"


def test_load_state_dict_rejects_another_curriculum(paper_curriculum):
    other = Curriculum([flat_stage("a"), flat_stage("b")])
    with pytest.raises(ValueError, match=r"for stages \['a', 'b'\].*has \['warmup'"):
        paper_curriculum().load_state_dict(other.state_dict())
    state = paper_curriculum().state_dict()
    del state["history"]
    with pytest.raises(ValueError, match=r"^config key state\.history is missing"):
        paper_curriculum().load_state_dict(state)
    state = paper_curriculum().state_dict()
    state["stage"] = "delta"
    with pytest.raises(ValueError, match=r"^state\.index=0 and state\.stage='delta' do not agree"):
        paper_curriculum().load_state_dict(state)
    state = paper_curriculum().state_dict()
    state["version"] = 99
    with pytest.raises(ValueError, match=r"^state\.version=99 must be one of \[1\]$"):
        paper_curriculum().load_state_dict(state)


@pytest.mark.parametrize(
    "edit, match",
    [
        (
            lambda s: s.update(extra=1),
            r"^state\.extra=1: Key 'extra' not in 'CurriculumStateConfig'; allowed: finished",
        ),
        (lambda s: s.update(index="1"), r"^state\.index='1' must be an integer >= 0$"),
        (lambda s: s.update(index=7), r"^state\.index=7 and state\.stage='alpha' do not agree"),
        (lambda s: s.update(frames_in_stage=-1), r"^state\.frames_in_stage=-1 must be an integer >= 0$"),
        (lambda s: s.update(total_frames=1.5), r"^state\.total_frames=1\.5 must be an integer >= 0$"),
        (lambda s: s.update(stop_after="zeta"), r"unknown stage 'zeta'"),
        (lambda s: s["history"][0].pop("noise"), r"^config key state\.history\[0\]\.noise is missing"),
        (lambda s: s["history"][0].update(x=1), r"Key 'x' not in 'StageRecordConfig'; allowed: frames, noise"),
        (lambda s: s["history"].append("abc"), r"^state\.history\[1\]: Invalid type"),
        (lambda s: s["history"][0].update(frames=-3), r"^state\.history\[0\]\.frames=-3 must be an integer >= 0$"),
        (lambda s: s["history"][0].update(reason="why"), r"^state\.history\[0\]\.reason='why' must be one of"),
    ],
)
def test_load_state_dict_refuses_bad_values_naming_them(paper_curriculum, edit, match):
    cur = paper_curriculum()
    cur.observe(0.2, 100)
    cur.advance()
    state = cur.state_dict()
    edit(state)
    with pytest.raises(ValueError, match=match):
        paper_curriculum().load_state_dict(state)
    with pytest.raises(ValueError, match=r"^a curriculum state must be a mapping, got list$"):
        paper_curriculum().load_state_dict([state])


def test_load_state_dict_takes_integral_float_counts(paper_curriculum):
    cur = paper_curriculum()
    cur.observe(0.5, 70)
    state = {**cur.state_dict(), "index": 0.0, "frames_in_stage": 70.0, "total_frames": 7e1}
    resumed = paper_curriculum()
    resumed.load_state_dict(state)
    assert resumed.state_dict() == cur.state_dict() and type(resumed.frames_in_stage) is int


def test_curriculum_pickles_with_its_progress(paper_curriculum):
    cur = paper_curriculum()
    cur.observe(0.2, 100)
    cur.advance()
    cur.observe(0.4, 5)
    clone = pickle.loads(pickle.dumps(cur))
    assert clone.state_dict() == cur.state_dict()
    assert clone.stages == cur.stages
    assert math.isclose(clone.min_policy_noise, 0.2)
