"""RayHistory: TorchRL's transform contract (specs, batched envs, replay buffers, nested keys;
ParallelEnv: test_parallel_contract.py) and its behaviour: reading j of the history is exactly
the one ``j * stride`` steps earlier, an episode starts on its first reading, a partial reset
restarts only its robots, and a network widened to read it computes what the memoryless one
did."""

from __future__ import annotations

import doctest

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded, LazyTensorStorage, ReplayBuffer
from torchrl.envs import Compose, SerialEnv, TransformedEnv
from torchrl.envs.utils import ExplorationType, check_env_specs, set_exploration_type

import sparsevis.transforms.history
from _ray_mock_env import NUM_RAYS, RayMockEnv, clean_rays
from sparsevis.policy import build_actor_critic, load_widened, observation_dims, network_config
from sparsevis.transforms import RayClip, RayHistory, sensor_pipeline


def clipped(step) -> torch.Tensor:
    return RayClip()._apply_transform(clean_rays(torch.as_tensor(step)))


def expected_history(step: torch.Tensor, frames: int, stride: int) -> torch.Tensor:
    """The readings at ``step - stride``, ``step - 2 stride``, ... (the first one before the
    episode had them), each reading's rays contiguous."""
    past = [clipped((step - j * stride).clamp(min=0)) for j in range(1, frames + 1)]
    return torch.cat(past, dim=-1)


def _mock_with_history(max_steps: int = 50):  # module level: SerialEnv's factory
    return TransformedEnv(RayMockEnv(max_steps=max_steps), Compose(RayClip(), RayHistory(3, stride=2)))


@pytest.mark.parametrize("batch_size", [(), (4,), (4, 3)])
def test_specs_and_batched_envs(batch_size):
    env = TransformedEnv(RayMockEnv(batch_size=batch_size), Compose(RayClip(), RayHistory(3, stride=2)))
    check_env_specs(env)
    spec = env.observation_spec["ray_history"]
    assert isinstance(spec, Bounded) and spec.shape == (*batch_size, 3 * NUM_RAYS)
    assert spec.space.low.min().item() == pytest.approx(0.1) and spec.space.high.max().item() == pytest.approx(8.0)
    r = env.rollout(3)
    assert torch.equal(r["rays"], clipped(torch.arange(3)).expand_as(r["rays"]))  # the rays themselves untouched


def test_serial_envs():
    env = SerialEnv(2, _mock_with_history)
    check_env_specs(env)
    r = env.rollout(7)
    assert torch.equal(r["ray_history"][1], expected_history(torch.arange(7), 3, 2))


@pytest.mark.parametrize("frames, stride", [(1, 1), (3, 2), (10, 10)])
def test_reading_j_is_the_one_j_strides_earlier_and_an_episode_starts_on_its_first(frames, stride):
    env = TransformedEnv(RayMockEnv(max_steps=200), Compose(RayClip(), RayHistory(frames, stride=stride)))
    r = env.rollout(120)
    k = torch.arange(120)
    assert torch.equal(r["ray_history"], expected_history(k, frames, stride))
    assert torch.equal(r["next", "ray_history"], expected_history(k + 1, frames, stride))


def test_only_the_robots_a_partial_reset_restarts_forget_their_past():
    env = TransformedEnv(RayMockEnv(batch_size=(3,), max_steps=50), Compose(RayClip(), RayHistory(2, stride=1)))
    td = env.reset()
    for _ in range(3):
        td = env.rand_step(td)["next"]
    td = td.clone().set("_reset", torch.tensor([[True], [False], [False]]))
    td = env.reset(td)  # robot 0 starts again at step 0, robots 1 and 2 are at step 3
    assert torch.equal(td["ray_history"][0], expected_history(torch.tensor(0), 2, 1))
    assert torch.equal(td["ray_history"][1:], expected_history(torch.tensor([3, 3]), 2, 1))


def test_nested_keys_replay_buffers_and_off():
    key, out = ("sensor", "rays"), ("sensor", "past")
    td = RayHistory(2, in_keys=[key], out_keys=[out])(TensorDict({key: torch.full((8, NUM_RAYS), 4.0)}, batch_size=[8]))
    assert td[out].shape == (8, 2 * NUM_RAYS) and (td[out] == 4.0).all()  # outside an env: its own episode
    rb = ReplayBuffer(storage=LazyTensorStorage(8), transform=RayHistory(2), batch_size=8)
    rb.extend(TensorDict(rays=torch.full((8, NUM_RAYS), 4.0), batch_size=[8]))
    assert rb.sample()["ray_history"].shape == (8, 2 * NUM_RAYS) and "ray_history" not in rb.storage[:].keys()
    off = TransformedEnv(RayMockEnv(max_steps=50), Compose(RayClip(), RayHistory(2, enabled=False))).rollout(5)
    assert torch.equal(off["ray_history"], torch.cat([off["rays"]] * 2, dim=-1))  # off: the current reading


def test_the_pipeline_writes_the_history_last_and_only_when_asked():
    assert "RayHistory" not in [type(t).__name__ for t in sensor_pipeline()]
    pipe = sensor_pipeline(history={"frames": 2, "stride": 3}, ablation={"rays": [8]})
    assert [type(t).__name__ for t in pipe] == ["RayClip", "RayAblation", "RayHistory"]
    r = TransformedEnv(RayMockEnv(max_steps=50), pipe).rollout(8)
    assert (r["ray_history"][:, [7, 7 + NUM_RAYS]] == 0.1).all()  # the history of what the policy saw: ablated


def test_a_widened_network_computes_what_the_memoryless_one_did():
    plain = {"name": "perceptual", "obs_keys": ["proprio", "rays"], "hidden": [16, 16], "init_std": 1.0, "min_std": 0.2}
    with_history = {
        **plain,
        "actor_extra_keys": ["ray_history"],
        "critic_obs_keys": ["proprio", "rays", "ray_history"],
    }
    dims = observation_dims(NUM_RAYS, False, history_frames=10)
    assert dims["ray_history"] == 10 * NUM_RAYS
    src_actor, src_critic, _ = build_actor_critic(network_config(plain), dims, 12)
    actor, critic, _ = build_actor_critic(network_config(with_history), dims, 12)
    assert load_widened(actor, src_actor.state_dict(), plain["obs_keys"], with_history["obs_keys"] + ["ray_history"])
    assert load_widened(critic, src_critic.state_dict(), plain["obs_keys"], with_history["critic_obs_keys"])
    td = TensorDict(proprio=torch.randn(5, dims["proprio"]), rays=torch.rand(5, NUM_RAYS) * 8, batch_size=[5]).set(
        "ray_history", torch.rand(5, dims["ray_history"]) * 8
    )
    with set_exploration_type(ExplorationType.DETERMINISTIC):
        assert torch.allclose(actor(td.clone())["action"], src_actor(td.clone())["action"])
    assert torch.allclose(critic(td.clone())["state_value"], src_critic(td.clone())["state_value"])


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: RayHistory(0), r"RayHistory\.frames=0 must be"),
        (lambda: RayHistory(2, stride=1.5), r"RayHistory\.stride=1\.5 must be"),
        (lambda: RayHistory(2, in_keys=["rays"], out_keys=["rays"]), "must differ from in_keys"),
        (lambda: sensor_pipeline(history={"frames": -1}), r"transforms\.history\.frames=-1 must be an integer >= 0"),
        (lambda: sensor_pipeline(history={"frame": 2}), "did you mean 'frames'"),
    ],
)
def test_bad_arguments_are_refused_by_name(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_doctests():
    result = doctest.testmod(sparsevis.transforms.history)
    assert result.attempted > 0 and result.failed == 0
