"""sparsevis.policy: the observation normaliser, the networks of Table II, the std floor,
the blind variant and policy files."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from torch import nn

from _train_util import env_for, load_ckpt, tiny_cfg
from sparsevis.policy import (
    RunningObsNorm,
    action_std_parameter,
    build_actor_critic,
    load_policy,
    policy_noise,
    network_config,
)

DIMS = {"proprio": 37, "rays": 11}


def _policy_cfg(name: str) -> dict:
    return tiny_cfg(f"policy={name}")["policy"]


def _linears(module: nn.Module) -> list[nn.Linear]:
    return [m for m in module.modules() if isinstance(m, nn.Linear)]


# --------------------------------------------------------------------------- RunningObsNorm
def test_running_norm_matches_numpy_over_all_batches():
    """Parallel Welford merge of batches of different sizes = statistics of the concatenation."""
    gen = torch.Generator().manual_seed(0)
    norm = RunningObsNorm(5)
    chunks = []
    for n in (7, 1, 64, 3, 250):
        x = torch.randn(n, 5, generator=gen, dtype=torch.float64) * torch.tensor([1, 2, 0.1, 5, 1e-3]) + torch.tensor(
            [0, -3, 10, 1, 2]
        )
        norm.update(x)
        chunks.append(x.numpy())
    data = np.concatenate(chunks)
    np.testing.assert_allclose(norm.mean.numpy(), data.mean(0), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(norm.var.numpy(), data.var(0), rtol=1e-4, atol=1e-9)
    assert float(norm.count) == len(data)


def test_running_norm_accepts_time_batched_input_and_ignores_empty_batches():
    gen = torch.Generator().manual_seed(1)
    x = torch.randn(4, 6, 3, generator=gen)  # [envs, time, features]
    norm = RunningObsNorm(3)
    norm.update(x)
    norm.update(torch.empty(0, 3))
    flat = x.reshape(-1, 3).numpy().astype(np.float64)
    np.testing.assert_allclose(norm.mean.numpy(), flat.mean(0), rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(norm.var.numpy(), flat.var(0), rtol=1e-4, atol=1e-7)
    assert float(norm.count) == 24


def test_running_norm_output_is_standardised_and_clipped():
    gen = torch.Generator().manual_seed(2)
    norm = RunningObsNorm(4, clip=3.0)
    x = torch.randn(1000, 4, generator=gen) * 2 + 1
    norm.update(x)
    y = norm(x)
    assert y.abs().max() <= 3.0
    expected = ((x - norm.mean) / torch.sqrt(norm.var + norm.eps)).clamp(-3, 3)
    torch.testing.assert_close(y, expected)
    far = norm(torch.full((2, 4), 1e6))
    assert torch.equal(far, torch.full((2, 4), 3.0))
    assert torch.equal(norm(torch.full((2, 4), -1e6)), torch.full((2, 4), -3.0))
    # a fresh normaliser is the identity inside the clip (mean 0, var 1)
    fresh = RunningObsNorm(4)
    z = torch.tensor([[0.5, -2.0, 9.0, 11.0]])
    torch.testing.assert_close(fresh(z), torch.tensor([[0.5, -2.0, 9.0, 10.0]]))


def test_running_norm_is_frozen_in_forward_and_saved():
    norm = RunningObsNorm(2)
    norm(torch.randn(10, 2))
    assert float(norm.count) == 0 and torch.equal(norm.mean, torch.zeros(2))
    norm.update(torch.tensor([[1.0, 2.0], [3.0, 6.0]]))
    assert set(norm.state_dict()) == {"mean", "var", "count"}
    other = RunningObsNorm(2)
    other.load_state_dict(norm.state_dict())
    assert torch.equal(other.mean, torch.tensor([2.0, 4.0]))
    assert torch.equal(other.var, torch.tensor([1.0, 4.0]))


# --------------------------------------------------------------------------- networks
def test_networks_follow_table2_and_share_one_normaliser():
    actor, critic, norm = build_actor_critic(network_config(_policy_cfg("perceptual")), DIMS, 12)
    for net, out in ((actor, 12), (critic, 1)):
        lin = _linears(net)
        assert [(layer.in_features, layer.out_features) for layer in lin] == [
            (48, 128),
            (128, 256),
            (256, 128),
            (128, out),
        ]
        assert sum(isinstance(m, nn.LeakyReLU) for m in net.modules()) == 3
        assert [m for m in net.modules() if isinstance(m, RunningObsNorm)] == [norm]
    td = _obs_td(2)
    out = actor(td)
    assert out["action"].shape == (2, 12) and out["scale"].shape == (2, 12)
    torch.testing.assert_close(out["scale"], torch.ones(2, 12))  # init_std = 1
    assert critic(td)["state_value"].shape == (2, 1)


def test_blind_policy_reads_no_rays():
    cfg = _policy_cfg("blind")
    assert cfg["obs_keys"] == ["proprio"]
    actor, critic, _ = build_actor_critic(network_config(cfg), DIMS, 12)
    assert _linears(actor)[0].in_features == 37
    assert _linears(critic)[0].in_features == 37
    assert actor.in_keys == ["proprio"]
    perceptual, _, _ = build_actor_critic(network_config(_policy_cfg("perceptual")), DIMS, 12)
    assert _linears(perceptual)[0].in_features == 48


def test_obs_keys_unknown_to_the_env_are_refused():
    cfg = dict(_policy_cfg("perceptual"), obs_keys=["proprio", "depth_image"])
    with pytest.raises(ValueError, match="depth_image"):
        build_actor_critic(network_config(cfg), DIMS, 12)


@pytest.mark.parametrize(
    "init_std,min_std,message",
    [
        (1.0, 0.0, "policy.min_std=0.0 must be > 0"),
        (0.1, 0.2, "policy.min_std=0.2 must be <= policy.init_std=0.1"),
        (1.0, -0.2, "policy.min_std=-0.2 must be > 0"),
        (1.0, math.nan, "policy.min_std=nan must be a finite number (no config key takes inf or nan)"),
    ],
)
def test_std_bounds_are_checked(init_std, min_std, message):
    """NetworkPolicyConfig's rules, which build_actor_critic holds a policy file's config to."""
    cfg = dict(_policy_cfg("perceptual"), init_std=init_std, min_std=min_std)
    with pytest.raises(ValueError) as err:
        build_actor_critic(network_config(cfg), DIMS, 12)
    assert str(err.value) == message


def test_policy_noise_is_the_mean_std_with_the_floor():
    actor, _, _ = build_actor_critic(network_config(dict(_policy_cfg("perceptual"), init_std=0.5)), DIMS, 12)
    assert policy_noise(actor, 0.2) == pytest.approx(0.5)
    log_std = action_std_parameter(actor)
    with torch.no_grad():
        log_std.copy_(torch.log(torch.tensor([0.1] * 6 + [0.6] * 6)))
    # dimensions below the floor count at the floor: mean(0.2 x 6, 0.6 x 6) = 0.4
    assert policy_noise(actor, 0.2) == pytest.approx(0.4)
    # and the action distribution's scale has the same floor
    with torch.no_grad():
        scale = actor(_obs_td(3))["scale"]
    torch.testing.assert_close(scale[0], torch.tensor([0.2] * 6 + [0.6] * 6))
    assert math.isclose(float(scale.mean()), policy_noise(actor, 0.2), rel_tol=1e-6)


def _obs_td(n: int):
    from tensordict import TensorDict

    gen = torch.Generator().manual_seed(n)
    return TensorDict(
        {"proprio": torch.randn(n, 37, generator=gen), "rays": torch.rand(n, 11, generator=gen) * 8}, batch_size=[n]
    )


# --------------------------------------------------------------------------- blind, trained
def test_trained_blind_policy_ignores_the_rays(blind_run, smoke_run):
    blind = load_policy(blind_run / "checkpoints" / "last.pt")
    assert blind.obs_keys == ["proprio"]
    assert _linears(blind.actor)[0].in_features == 37
    perceptual = load_policy(smoke_run[0] / "checkpoints" / "last.pt")
    env = env_for(blind, num_envs=2)
    try:
        td = env.reset()
    finally:
        env.close()
    assert "rays" in td.keys()
    other = td.clone()
    other["rays"] = torch.flip(td["rays"], dims=[-1]) * 0.5 + 0.3
    assert not torch.equal(other["rays"], td["rays"])
    assert torch.equal(blind.act(td.clone())["action"], blind.act(other.clone())["action"])
    assert torch.equal(blind.act(td.clone().exclude("rays"))["action"], blind.act(td.clone())["action"])
    # the perceptual policy, same proprioception, does react to the rays
    assert not torch.equal(perceptual.act(td.clone())["action"], perceptual.act(other.clone())["action"])


# --------------------------------------------------------------------------- policy files
def test_load_policy_from_a_run_directory(smoke_run):
    run_dir = smoke_run[0]
    from_dir = load_policy(run_dir)
    from_file = load_policy(run_dir / "checkpoints" / "last.pt")
    assert from_dir.path.endswith("checkpoints/last.pt")
    sd_a, sd_b = from_dir.actor.state_dict(), from_file.actor.state_dict()
    assert all(torch.equal(sd_a[k], sd_b[k]) for k in sd_a)
    assert from_file.meta["frames"] == 32
    assert from_file.env_cfg == load_ckpt(run_dir / "checkpoints" / "last.pt")["config"]["env"]


def test_load_policy_errors(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_policy(tmp_path / "nothing.pt")
    with pytest.raises(FileNotFoundError):
        load_policy(tmp_path)  # a directory without policy.pt / checkpoints/last.pt
    (tmp_path / "junk.pt").write_bytes(b"not a torch file")
    with pytest.raises(ValueError, match="readable"):
        load_policy(tmp_path / "junk.pt")
    torch.save({"weights": 1}, tmp_path / "foreign.pt")
    with pytest.raises(ValueError, match="sparsevis policy"):
        load_policy(tmp_path / "foreign.pt")


def test_load_policy_refuses_weights_that_do_not_fit_their_config(smoke_run, tmp_path):
    payload = load_ckpt(smoke_run[0] / "checkpoints" / "last.pt")["policy"]
    payload["policy_cfg"] = dict(payload["policy_cfg"], hidden=[64, 64])
    from sparsevis.checkpoint import save_checked

    save_checked(payload, tmp_path / "bad.pt")  # a consistent file (its checksum renewed) of bad weights
    with pytest.raises(ValueError, match="does not match"):
        load_policy(tmp_path / "bad.pt")
