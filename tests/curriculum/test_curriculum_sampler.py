"""The task sampler reproduces the paper's p(T) and command ranges, deterministically."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from sparsevis.curriculum import TERRAIN_KINDS, Stage, StageSampler, TaskDraw

STAGES = ["warmup", "alpha", "beta", "gamma", "delta", "uniform"]
N = 20_000
SEED = 20230512

# 0.999 quantiles of the chi-squared distribution (standard table values; checked below
# against the closed-form survival function).
CHI2_999 = {1: 10.828, 2: 13.816, 3: 16.266, 4: 18.467, 9: 27.877}


def chi2_sf(x: float, k: int) -> float:
    """P(X > x) for X ~ chi-squared with integer k degrees of freedom (closed form)."""
    if k % 2 == 0:
        term, total = 1.0, 1.0
        for i in range(1, k // 2):
            term *= (x / 2) / i
            total += term
        return math.exp(-x / 2) * total
    total = math.erfc(math.sqrt(x / 2))
    term = math.sqrt(2 * x / math.pi) * math.exp(-x / 2)
    for i in range(1, (k - 1) // 2 + 1):
        total += term
        term *= x / (2 * i + 1)
    return total


def chi2_stat(counts: np.ndarray, probs: np.ndarray) -> float:
    expected = counts.sum() * probs
    return float(((counts - expected) ** 2 / expected).sum())


def draws_of(stage: Stage, n: int = N, seed: int = SEED):
    rng = np.random.default_rng(seed)
    sampler = StageSampler(stage)
    draws = [sampler.sample(rng) for _ in range(n)]
    return draws, (
        np.array([d.terrain for d in draws]),
        np.array([d.vx for d in draws]),
        np.array([d.vy for d in draws]),
    )


@pytest.fixture(scope="module")
def samples(all_stages):
    return {name: draws_of(all_stages[name]) for name in STAGES}


@pytest.mark.parametrize("k", sorted(CHI2_999))
def test_chi2_table_is_the_0999_quantile(k):
    assert chi2_sf(CHI2_999[k], k) == pytest.approx(1e-3, rel=1e-3)


def test_chi2_sf_matches_known_values():
    # P(chi2_2 > x) = exp(-x/2); P(chi2_1 > 3.841) = 0.05.
    assert chi2_sf(3.0, 2) == pytest.approx(math.exp(-1.5))
    assert chi2_sf(3.841459, 1) == pytest.approx(0.05, rel=1e-5)


@pytest.mark.parametrize("name", STAGES)
def test_terrain_frequencies_match_paper(name, samples, paper_table):
    probs, _ = paper_table[name]
    _, (terrain, _, _) = samples[name]
    kinds = list(probs)
    assert set(np.unique(terrain)) == set(kinds)  # no draw on a kind of probability 0
    counts = np.array([(terrain == k).sum() for k in kinds])
    dof = len(kinds) - 1
    if dof == 0:
        assert counts[0] == N
        return
    stat = chi2_stat(counts, np.array([probs[k] for k in kinds]))
    assert stat < CHI2_999[dof], (name, dict(zip(kinds, counts)), stat)


def test_chi2_check_detects_wrong_probabilities(samples, paper_table):
    # The same goodness-of-fit check rejects alpha's draws against the uniform baseline's
    # p(T): the test has power, it is not vacuous.
    _, (terrain, _, _) = samples["alpha"]
    kinds = ["flat", "step", "ramp", "stairs"]
    counts = np.array([(terrain == k).sum() for k in kinds])
    assert chi2_stat(counts, np.full(4, 0.25)) > 100 * CHI2_999[3]


@pytest.mark.parametrize("name", STAGES)
def test_command_ranges_match_paper(name, samples, paper_table):
    _, ranges = paper_table[name]
    _, (terrain, vx, vy) = samples[name]
    for kind, ((vx_lo, vx_hi), (vy_lo, vy_hi), zero_below) in ranges.items():
        on = terrain == kind
        n = on.sum()
        assert n > 1000
        x, y = vx[on], vy[on]
        gap = 0.01  # P(no draw within 0.01 of a bound) < (1 - 0.01/1.4)^1000 ~ 1e-3 at worst
        # vx: inside the range, both bounds approached
        assert x.min() >= vx_lo and x.max() <= vx_hi
        assert x.min() < vx_lo + gap and x.max() > vx_hi - gap
        # clipping: no nonzero |vx| below zero_below, and the zero fraction is the clipped
        # share of the range (5 sigma)
        nonzero = x[x != 0.0]
        if zero_below > 0:
            assert np.abs(nonzero).min() >= zero_below
            assert np.abs(nonzero).min() < zero_below + gap
            clipped = (min(vx_hi, zero_below) - max(vx_lo, -zero_below)) / (vx_hi - vx_lo)
            frac = np.mean(x == 0.0)
            assert abs(frac - clipped) < 5 * math.sqrt(clipped * (1 - clipped) / n)
        else:
            assert nonzero.size == n
        # vy: a constant when the range is a point, else inside and both bounds approached
        if vy_lo == vy_hi:
            assert np.all(y == vy_lo)
        else:
            assert y.min() >= vy_lo and y.max() <= vy_hi
            assert y.min() < vy_lo + gap and y.max() > vy_hi - gap


def test_warmup_facts(samples):
    _, (terrain, vx, vy) = samples["warmup"]
    assert np.all(terrain == "flat")
    zeros = np.mean(vx == 0.0)
    assert abs(zeros - 0.15 / 0.7) < 0.015  # 5 sigma at N = 20k
    assert not np.any((vx != 0.0) & (np.abs(vx) < 0.15))
    assert np.all((vx >= 0) & (vx <= 0.7))
    assert np.all(vy == 0.0)


def test_warmup_nonzero_vx_is_uniform(samples):
    # the non-clipped forward velocities are uniform on [0.15, 0.7): 10 equal bins, chi2
    _, (_, vx, _) = samples["warmup"]
    x = vx[vx != 0.0]
    counts, _ = np.histogram(x, bins=10, range=(0.15, 0.7))
    assert counts.sum() == x.size
    assert chi2_stat(counts, np.full(10, 0.1)) < CHI2_999[9]


def test_stage_specific_facts(samples):
    obstacles = ("step", "ramp", "stairs")
    for name in ("alpha", "beta", "gamma", "delta", "uniform"):
        _, (terrain, vx, vy) = samples[name]
        on = np.isin(terrain, obstacles)
        assert np.all((vx[on] >= 0.15) & (vx[on] <= 0.7)), name  # forward only
        assert np.all(vy[on] == 0.0), name  # obstacles never get a lateral command
    flat = lambda name: samples[name][1][0] == "flat"  # noqa: E731
    _, (_, vx, vy) = samples["alpha"]
    assert np.all(vy[flat("alpha")] == 0.0)
    _, (_, vx, vy) = samples["beta"]
    assert np.all((vy[flat("beta")] >= -0.3) & (vy[flat("beta")] <= 0.0))
    assert np.all(vx[flat("beta")] >= 0.0)
    _, (_, vx, vy) = samples["gamma"]
    assert np.any(vx[flat("gamma")] < -0.15)  # backward walking
    assert np.all(vy[flat("gamma")] <= 0.0)
    _, (_, vx, vy) = samples["delta"]
    assert np.any(vy[flat("delta")] > 0.0) and np.any(vy[flat("delta")] < 0.0)


def test_draws_are_task_draws_with_zero_yaw(samples):
    for name in STAGES:
        draws, _ = samples[name]
        assert all(type(d) is TaskDraw for d in draws[:200])
        assert all(d.yaw_ref == 0.0 and d.yaw_lead is None for d in draws)
        assert all(d.terrain in TERRAIN_KINDS for d in draws)
        assert all(type(d.vx) is float and type(d.vy) is float for d in draws[:200])


def test_same_seed_same_draws(all_stages):
    stage = all_stages["delta"]
    a, _ = draws_of(stage, 500, seed=7)
    b, _ = draws_of(stage, 500, seed=7)
    c, _ = draws_of(stage, 500, seed=8)
    assert a == b
    assert a != c


def test_pickled_sampler_draws_identically(all_stages):
    # sub-environments may run in other processes: a pickled copy must behave the same
    sampler = StageSampler(all_stages["gamma"])
    clone = pickle.loads(pickle.dumps(sampler))
    assert clone == sampler
    r1, r2 = np.random.default_rng(3), np.random.default_rng(3)
    assert [sampler.sample(r1) for _ in range(300)] == [clone.sample(r2) for _ in range(300)]


def test_each_draw_consumes_exactly_three_uniforms(all_stages):
    # a fixed consumption keeps each sub-environment's random stream aligned across stages
    for name in STAGES:
        sampler = StageSampler(all_stages[name])
        r1, r2 = np.random.default_rng(11), np.random.default_rng(11)
        for _ in range(5):
            sampler.sample(r1)
            r2.random(3)
        assert r1.random() == r2.random(), name


def test_sampling_does_not_depend_on_config_key_order(all_stages):
    alpha = all_stages["alpha"]
    shuffled = Stage(
        name="alpha",
        terrain_probs={k: alpha.terrain_probs[k] for k in ("stairs", "flat", "ramp", "step")},
        commands={k: alpha.commands[k] for k in ("ramp", "stairs", "step", "flat")},
    )
    assert shuffled == alpha
    r1, r2 = np.random.default_rng(5), np.random.default_rng(5)
    assert [StageSampler(alpha).sample(r1) for _ in range(300)] == [
        StageSampler(shuffled).sample(r2) for _ in range(300)
    ]


def test_sampler_rejects_non_stage():
    with pytest.raises(TypeError, match="dict"):
        StageSampler({"flat": 1.0})
