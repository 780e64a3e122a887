"""The asymmetric critic (+critic=privileged; an A/B candidate, not the paper's): the value
function reads the privileged terrain features, the policy does not, and starting it from a
plain policy starts it at exactly that policy's value function."""

from __future__ import annotations

import pytest
import torch

from _train_util import PLAIN_POLICY, load_ckpt, obs_dims, random_obs, randomise_weights, read_log, tiny_cfg
from sparsevis.envs.privileged import PRIVILEGED_DIM
from sparsevis.policy import (
    network_config,
    build_actor_critic,
    critic_extra_norm,
    env_observation_dims,
    load_policy,
    widened_critic_state,
)
from sparsevis.training.loop import train

PLAIN = PLAIN_POLICY
ASYMMETRIC = {**PLAIN, "critic_obs_keys": ["proprio", "rays", "privileged"]}
DIMS = obs_dims()


def _obs(n=6, seed=0):
    return random_obs(n, seed)


def test_the_policy_reads_the_papers_inputs_and_the_critic_also_the_privileged_ones():
    actor, critic, norm = build_actor_critic(network_config(ASYMMETRIC), DIMS, 12)
    assert actor.in_keys == ["proprio", "rays"]
    assert critic.in_keys == ["proprio", "rays", "privileged"]
    extra = critic_extra_norm(critic)
    assert extra is not None and extra.mean.shape == (PRIVILEGED_DIM,)
    assert critic_extra_norm(build_actor_critic(network_config(PLAIN), DIMS, 12)[1]) is None
    # the critic's value moves with the privileged inputs, the policy's action does not
    td = _obs()
    other = td.clone().set("privileged", td["privileged"] + 1.0)
    torch.manual_seed(0)
    randomise_weights(critic)  # non-zero weights everywhere (the output layer starts tiny)
    with torch.no_grad():
        assert not torch.equal(critic(td.clone())["state_value"], critic(other.clone())["state_value"])
        assert torch.equal(actor(td.clone())["loc"], actor(other.clone())["loc"])


def test_a_widened_critic_starts_at_the_plain_critics_values_and_keeps_the_shared_normaliser():
    torch.manual_seed(1)
    _, plain, plain_norm = build_actor_critic(network_config(PLAIN), DIMS, 12)
    plain_norm.update(torch.randn(100, 48) * 3 + 1)
    _, wide, _ = build_actor_critic(network_config(ASYMMETRIC), DIMS, 12)
    wide.load_state_dict(widened_critic_state(plain.state_dict(), wide))
    td = _obs(seed=2)
    with torch.no_grad():  # equal up to float32 rounding (a wider matrix product sums in another order)
        torch.testing.assert_close(wide(td.clone())["state_value"], plain(td.clone())["state_value"], rtol=0, atol=1e-6)
    assert torch.equal(critic_extra_norm(wide).count, torch.tensor(0.0))


@pytest.mark.parametrize(
    "policy, env_privileged, message",
    [
        (
            {**PLAIN, "critic_obs_keys": ["proprio", "rays", "privileged"]},
            False,
            r"privileged needs env.privileged_obs",
        ),
        ({**PLAIN, "critic_obs_keys": ["rays", "proprio"]}, True, "must start with policy.obs_keys"),
        ({**PLAIN, "critic_obs_keys": ["proprio", "rays", "rays"]}, True, "name each key once"),
        (
            {**PLAIN, "obs_keys": ["proprio", "proprio"]},
            True,
            r"^policy\.obs_keys=\['proprio', 'proprio'\] must name each",
        ),
    ],
)
def test_bad_critic_inputs_are_refused_naming_them(policy, env_privileged, message):
    dims = dict(DIMS) if env_privileged else {k: v for k, v in DIMS.items() if k != "privileged"}
    with pytest.raises(ValueError, match=message):
        build_actor_critic(network_config(policy), dims, 12)


def test_env_observation_dims_include_the_privileged_features_only_when_the_env_emits_them():
    cfg = tiny_cfg()["env"]
    assert "privileged" not in env_observation_dims(cfg)
    assert env_observation_dims({**cfg, "privileged_obs": True})["privileged"] == PRIVILEGED_DIM


def test_training_from_a_plain_policy_widens_its_critic_and_learns_the_new_normaliser(smoke_run, tmp_path):
    plain_run = smoke_run[0]
    run_dir = tmp_path / "asymmetric"
    train(tiny_cfg("+critic=privileged", "total_frames=32", f"init_from={plain_run}"), run_dir)
    assert len(read_log(run_dir)[1]) == 2
    ckpt = load_ckpt(run_dir / "checkpoints" / "last.pt")
    assert ckpt["policy"]["policy_cfg"]["critic_obs_keys"] == ["proprio", "rays", "privileged"]
    policy = load_policy(str(run_dir))
    assert policy.obs_keys == ["proprio", "rays"]
    assert critic_extra_norm(policy.critic).count.item() == 32  # two batches of 16 frames
    # the policy file runs where the env has no privileged observation (evaluation, export)
    assert set(policy.actor.in_keys) == {"proprio", "rays"}
