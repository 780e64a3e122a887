"""RayBias, RayScale, RayStuck and RayLatency: TorchRL's transform contract (specs, batched envs,
replay buffers, nested keys; ParallelEnv: test_parallel_contract.py) and the per-episode
behaviour: latency shifts by exactly ``steps``, a bias is constant within an episode and differs
across episodes, only the robots a partial reset restarts draw anew, 0 is the identity, bounds
are kept in the spec."""

from __future__ import annotations

import doctest
import functools

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Composite, LazyTensorStorage, ReplayBuffer, Unbounded
from torchrl.envs import Compose, SerialEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs

import sparsevis.transforms.episode_faults
from _ray_mock_env import NUM_RAYS, RayMockEnv, clean_rays
from sparsevis.transforms import RayBias, RayClip, RayLatency, RayScale, RayStuck, sensor_pipeline

BATCH_SHAPES = [(), (4,), (4, 3)]
FAULTS = {
    "bias": lambda: RayBias(0.05, clip=(0.1, 8.0)),
    "scale": lambda: RayScale(0.05, clip=(0.1, 8.0)),
    "stuck": lambda: RayStuck(0.5),
    "latency": lambda: RayLatency(2),
}
IN_RANGE = slice(1, 9)  # rays 2-9 of the mock env: inside 0.1-8 m, changing every step


def clipped(step) -> torch.Tensor:
    return RayClip()._apply_transform(clean_rays(torch.as_tensor(step)))


def _mock_with(kind: str, max_steps: int = 50):  # module level: SerialEnv's factory
    return TransformedEnv(RayMockEnv(max_steps=max_steps), Compose(RayClip(), FAULTS[kind]()))


@pytest.mark.parametrize("kind", sorted(FAULTS))
class TestEpisodeFaultContract:
    @pytest.mark.parametrize("batch_size", BATCH_SHAPES)
    def test_single_trans_env_check(self, kind, batch_size, seeded):
        env = TransformedEnv(RayMockEnv(batch_size=batch_size), Compose(RayClip(), FAULTS[kind]()))
        check_env_specs(env)
        spec = env.observation_spec["rays"]
        assert isinstance(spec, Bounded)  # re-clipped (bias, scale) or untouched (stuck, latency)
        r = env.rollout(3)
        assert all(spec.is_in(r[..., t]["rays"]) for t in range(3))

    def test_serial_and_trans_serial_env_check(self, kind, seeded):
        check_env_specs(SerialEnv(2, functools.partial(_mock_with, kind)))
        check_env_specs(TransformedEnv(SerialEnv(2, RayMockEnv), Compose(RayClip(), FAULTS[kind]())))

    def test_nested_keys_and_replay_buffer(self, kind, seeded):
        key, out = ("sensor", "rays"), ("sensor", "faulty")
        t = {
            "bias": lambda: RayBias(0.05, in_keys=[key], out_keys=[out]),
            "scale": lambda: RayScale(0.05, in_keys=[key], out_keys=[out]),
            "stuck": lambda: RayStuck(1.0, in_keys=[key], out_keys=[out]),
            "latency": lambda: RayLatency(1, in_keys=[key], out_keys=[out]),
        }[kind]()
        td = t(TensorDict({key: torch.full((8, NUM_RAYS), 4.0)}, batch_size=[8]))
        assert td[out].shape == (8, NUM_RAYS) and (td[key] == 4.0).all()
        rb = ReplayBuffer(storage=LazyTensorStorage(8), transform=FAULTS[kind](), batch_size=8)
        rb.extend(TensorDict(rays=torch.full((8, NUM_RAYS), 4.0), batch_size=[8]))
        rb.sample()
        assert (rb.storage[:]["rays"] == 4.0).all()  # stored data stays clean

    def test_disabled_is_the_identity(self, kind):
        t = FAULTS[kind]()
        t.enabled = False
        env = TransformedEnv(RayMockEnv(max_steps=50), Compose(RayClip(), t))
        r = env.rollout(5)
        assert torch.equal(r["rays"], clipped(torch.arange(5)))


def test_latency_shifts_by_exactly_its_steps_and_starts_on_the_first_reading():
    for steps in (0, 1, 3):
        env = TransformedEnv(RayMockEnv(max_steps=50), Compose(RayClip(), RayLatency(steps)))
        r = env.rollout(8)
        k = torch.arange(8)
        expected = clipped((k - steps).clamp(min=0))  # before the delay line fills: the first reading
        assert torch.equal(r["rays"], expected), steps
        assert torch.equal(r["next", "rays"], clipped((k + 1 - steps).clamp(min=0))), steps


def test_a_bias_is_constant_within_an_episode_and_differs_across_episodes(seeded):
    env = TransformedEnv(RayMockEnv(max_steps=4), Compose(RayClip(), RayBias(0.05)))
    offsets = []
    for _ in range(2):
        r = env.rollout(4)  # one episode: reset, then 4 steps to its end
        bias = (r["rays"] - clipped(torch.arange(4)))[:, IN_RANGE]
        assert torch.allclose(bias, bias[:1].expand_as(bias), atol=1e-6)  # constant within it
        offsets.append(bias[0])
    assert (offsets[0] != offsets[1]).all()  # a new episode, new offsets
    assert 0 < offsets[0].abs().mean() < 0.05 * 4


def test_a_scale_is_a_gain_per_ray_and_episode(seeded):
    env = TransformedEnv(RayMockEnv(max_steps=4), Compose(RayClip(), RayScale(0.1)))
    r = env.rollout(4)
    gain = (r["rays"] / clipped(torch.arange(4)))[:, IN_RANGE]
    assert torch.allclose(gain, gain[:1].expand_as(gain), atol=1e-5) and (gain[0] != 1).all()


def test_a_stuck_ray_keeps_its_first_reading_and_p_zero_is_the_identity(seeded):
    env = TransformedEnv(RayMockEnv(max_steps=50), Compose(RayClip(), RayStuck(1.0)))
    r = env.rollout(5)
    assert torch.equal(r["rays"], clipped(torch.zeros(5)))  # every ray frozen at step 0
    env = TransformedEnv(RayMockEnv(batch_size=(500,), max_steps=50), Compose(RayClip(), RayStuck(0.3)))
    r = env.rollout(3)
    frozen = (r["rays"][:, 2] == r["rays"][:, 0])[:, IN_RANGE]
    assert frozen.float().mean().item() == pytest.approx(0.3, abs=0.03)
    r0 = TransformedEnv(RayMockEnv(max_steps=50), Compose(RayClip(), RayStuck(0.0))).rollout(4)
    assert torch.equal(r0["rays"], clipped(torch.arange(4)))


def test_only_the_robots_a_partial_reset_restarts_draw_anew(seeded):
    env = TransformedEnv(RayMockEnv(batch_size=(3,), max_steps=50), Compose(RayClip(), RayBias(0.05)))
    td = env.reset()
    td = env.rand_step(td)
    before = td["next", "rays"] - clipped(torch.ones(3))
    td = td["next"].clone().set("_reset", torch.tensor([[True], [False], [False]]))
    td = env.reset(td)  # robot 0 starts again at step 0, robots 1 and 2 go on from step 1
    after = env.rand_step(td)["next", "rays"] - clipped(torch.tensor([1, 2, 2]))
    assert torch.allclose(after[1:], before[1:])  # robots 1 and 2 keep their offsets
    assert (after[0, IN_RANGE] != before[0, IN_RANGE]).all()  # robot 0: a new episode, new offsets


def test_calibration_specs_are_honest():
    base = Composite(rays=Bounded(0.1, 8.0, shape=(NUM_RAYS,)))
    assert isinstance(RayBias(0.05).transform_observation_spec(base.clone())["rays"], Unbounded)
    spec = RayScale(0.05, clip=(0.2, 6.0)).transform_observation_spec(base.clone())["rays"]
    assert isinstance(spec, Bounded) and spec.space.high.max().item() == pytest.approx(6.0)
    assert RayLatency(2).transform_observation_spec(base.clone())["rays"] == base["rays"]


def test_the_pipeline_chains_every_fault_in_order():
    pipe = sensor_pipeline(
        scale={"std": 0.02}, bias={"std": 0.02}, stuck={"p": 0.1}, latency={"steps": 2}, noise={"std": 0.01}
    )
    assert [type(t).__name__ for t in pipe] == ["RayClip", "RayScale", "RayBias", "RayNoise", "RayStuck", "RayLatency"]
    check_env_specs(TransformedEnv(RayMockEnv(batch_size=(2,)), pipe))


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: RayBias(-0.1), r"RayBias\.std=-0\.1 must be"),
        (lambda: RayScale(0.1, clip=(1.0, 0.5)), "low must be strictly lower than high"),
        (lambda: RayStuck(2.0), r"RayStuck\.p=2\.0 must be"),
        (lambda: RayLatency(1.5), r"RayLatency\.steps=1\.5 must be"),
        (lambda: RayLatency(-1), r"RayLatency\.steps=-1 must be"),
    ],
)
def test_bad_arguments_are_refused_by_name(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_doctests():
    result = doctest.testmod(sparsevis.transforms.episode_faults)
    assert result.attempted > 0 and result.failed == 0
