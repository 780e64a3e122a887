"""Metric functions on synthetic trajectories with known answers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sparsevis.evaluation import metrics
from sparsevis.evaluation.metrics import ErrorStats


def test_constant_error_gives_mse_of_its_square_and_zero_std():
    s = metrics.error_stats(np.full(500, 0.1))
    assert s.n == 500
    assert s.mse == pytest.approx(0.01)
    assert s.mean == pytest.approx(0.1)
    assert s.std == pytest.approx(0.0, abs=1e-12)


def test_sinusoid_over_whole_periods_has_zero_mean_and_amplitude_over_root_two():
    a, offset = 0.3, 0.05
    t = np.arange(1000) / 1000.0  # 4 whole periods sampled uniformly
    s = metrics.error_stats(offset + a * np.sin(2 * math.pi * 4 * t))
    assert s.mean == pytest.approx(offset, abs=1e-12)
    assert s.std == pytest.approx(a / math.sqrt(2), rel=1e-9)
    assert s.mse == pytest.approx(offset**2 + a**2 / 2, rel=1e-9)


def test_mse_is_mean_squared_plus_std_squared():
    rng = np.random.default_rng(0)
    s = metrics.error_stats(rng.normal(0.2, 0.5, size=777))
    assert s.mse == pytest.approx(s.mean**2 + s.std**2, rel=1e-12)


def test_pooling_per_episode_stats_equals_stats_of_the_pooled_sample():
    rng = np.random.default_rng(1)
    samples = [rng.normal(m, sd, size=n) for m, sd, n in ((0.1, 0.2, 30), (-0.3, 0.05, 200), (0.0, 1.0, 7))]
    pooled = metrics.pool(metrics.error_stats(x) for x in samples)
    direct = metrics.error_stats(np.concatenate(samples))
    assert pooled.n == direct.n == 237
    for k in ("mse", "mean", "std"):
        assert getattr(pooled, k) == pytest.approx(getattr(direct, k), rel=1e-12)


def test_empty_samples_are_nan_and_ignored_by_pool():
    assert math.isnan(metrics.error_stats([]).mean)
    assert metrics.pool([ErrorStats.empty(), metrics.error_stats([1.0, 3.0])]).mean == 2.0
    with pytest.raises(ValueError, match="non-finite"):
        metrics.error_stats([0.0, math.nan])


def test_counted_steps_skip_the_first_second_and_stop_at_the_episode_end():
    mask = metrics.counted_steps([300, 50, 150], n_steps=300, control_dt=0.01, skip_s=1.0)
    # step k is at t = (k + 1) * 0.01 s; t > 1 s from k = 100 on.
    assert mask[0].sum() == 200 and mask[0, 100] and not mask[0, 99]
    assert mask[1].sum() == 0  # shorter than skip_s
    assert mask[2].sum() == 50 and mask[2, 149] and not mask[2, 150]


def test_masked_stats_of_a_constant_error_block():
    errors = np.zeros((2, 400))
    errors[:, 100:] = 0.1
    mask = metrics.counted_steps([400, 250], 400, 0.01)
    per_ep = metrics.masked_error_stats(errors, mask)
    assert [s.n for s in per_ep] == [300, 150]
    pooled = metrics.pool(per_ep)
    assert (pooled.mse, pooled.mean) == (pytest.approx(0.01), pytest.approx(0.1))
    assert pooled.std == pytest.approx(0.0, abs=1e-9)


def test_success_rate():
    assert metrics.success_rate([True, True, False, True]) == 0.75
    assert math.isnan(metrics.success_rate([]))


def test_ratio_row_of_table_iv():
    ref = ErrorStats(10, mse=0.02, mean=0.01, std=0.15)
    row = ErrorStats(10, mse=0.04, mean=-0.005, std=0.15)
    r = metrics.ratio_row(row, ref)
    assert r == {"mse": pytest.approx(2.0), "mean": pytest.approx(-0.5), "std": pytest.approx(1.0)}
    assert math.isnan(metrics.ratio(1.0, 0.0))


def test_first_crossing_time_and_planar_distance():
    x = np.array([0.0, 0.5, 1.0, 1.5, 2.0])
    assert metrics.first_crossing_time(x, 1.2, 0.01) == pytest.approx(0.04)
    assert math.isnan(metrics.first_crossing_time(x, 1.2, 0.01, length=3))
    assert metrics.planar_distance([[0, 0], [1, 1], [3, 4]]) == pytest.approx(5.0)


def test_fall_causes_are_counted_per_cause_most_frequent_first():
    from sparsevis.evaluation.records import count_fall_causes

    records = [
        {"fall_cause": "tilt contact:LH_HIP"},
        {"fall_cause": "contact:LH_HIP"},
        {"fall_cause": ""},
        {"fall_cause": "height"},
        {"fall_cause": "contact:LH_HIP height"},
        {},
    ]
    assert count_fall_causes(records) == "contact:LH_HIP 3, height 2, tilt 1"
    assert count_fall_causes([{"fall_cause": ""}]) == ""
