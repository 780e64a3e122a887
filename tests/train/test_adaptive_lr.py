"""algo.desired_kl: rsl_rl's adaptive learning rate (legged_gym's PPO), off by default (the paper's
fixed rate). The rule, the KL it reads, and a run that adapts, logs and saves its rate."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict

from _train_util import FRAMES_PER_ITER, finite, load_ckpt, read_log, tiny_cfg
from sparsevis.config import check_config_schema
from sparsevis.policy import build_actor_critic, network_config
from sparsevis.training.update import LR_MAX, LR_MIN, adapted_lr, policy_kl


def test_the_rate_follows_rsl_rls_rule():
    d = 0.01
    assert adapted_lr(1e-3, 0.03, d) == pytest.approx(1e-3 / 1.5)  # KL above twice the target
    assert adapted_lr(1e-3, 0.004, d) == pytest.approx(1e-3 * 1.5)  # below half of it
    assert adapted_lr(1e-3, 0.01, d) == 1e-3  # near it: kept
    assert adapted_lr(1e-3, 0.0, d) == 1e-3  # no change of policy measured: kept (rsl_rl: kl > 0)
    assert adapted_lr(1.2e-5, 1.0, d) == LR_MIN and adapted_lr(9e-3, 1e-6, d) == LR_MAX


def _actor_and_batch(n: int = 64):
    cfg = {"name": "p", "obs_keys": ["proprio", "rays"], "hidden": [16], "init_std": 0.5, "min_std": 0.2}
    actor = build_actor_critic(network_config(cfg), {"proprio": 37, "rays": 11}, 12)[0]
    td = TensorDict({"proprio": torch.randn(n, 37), "rays": torch.rand(n, 11)}, [n])
    with torch.no_grad():
        actor(td)  # the batch as collected: its loc and scale
    return actor, td


def test_the_kl_is_zero_on_policy_and_the_gaussian_kl_of_a_shifted_mean():
    actor, td = _actor_and_batch()
    assert policy_kl(td, actor) == pytest.approx(0.0, abs=1e-9)
    delta = 0.1
    shifted = td.clone()
    shifted["loc"] = td["loc"] + delta  # the policy the batch came from had its means 0.1 higher
    sigma = td["scale"]
    expected = float((delta**2 / (2 * sigma**2)).sum(-1).mean())  # KL of equal-variance Gaussians
    assert policy_kl(shifted, actor) == pytest.approx(expected, rel=1e-4)
    assert torch.equal(shifted["loc"], td["loc"] + delta)  # the batch keeps its old means


def test_a_run_with_desired_kl_adapts_logs_and_saves_its_rate(tmp_path):
    from sparsevis.training.loop import train

    lr = 2.0e-4  # conf/algo/ppo.yaml
    # a target far below any update's KL: every minibatch after the first divides the rate
    train(tiny_cfg(f"total_frames={2 * FRAMES_PER_ITER}", "algo.desired_kl=1e-12"), tmp_path / "run")
    _, rows = read_log(tmp_path / "run")
    rates = [float(r["learning_rate"]) for r in rows]
    assert all(finite(r["approx_kl"]) and float(r["approx_kl"]) > 0 for r in rows)
    assert rates[0] < lr and rates[1] < rates[0]
    assert math.isclose(rates[1], max(LR_MIN, lr / 1.5 ** (2 * 4 * 2 - 1)))  # 16 minibatches, the 1st at KL 0
    saved = load_ckpt(tmp_path / "run" / "checkpoints" / "last.pt")
    assert saved["optimizer"]["param_groups"][0]["lr"] == rates[1]  # a resume goes on from it


def test_without_desired_kl_the_rate_stays_the_papers(smoke_run):
    run_dir, _, _ = smoke_run
    _, rows = read_log(run_dir)
    assert [float(r["learning_rate"]) for r in rows] == [2.0e-4] * len(rows)
    assert [r["approx_kl"] for r in rows] == [""] * len(rows)


@pytest.mark.parametrize("value", [0.0, -0.01])
def test_a_desired_kl_that_is_not_positive_is_refused(value):
    with pytest.raises(ValueError, match=rf"algo.desired_kl={value} must be > 0"):
        check_config_schema("train", tiny_cfg(f"algo.desired_kl={value}"))
