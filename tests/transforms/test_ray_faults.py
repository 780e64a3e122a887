"""RayDropout and RaySpikes: TorchRL's transform contract (specs, batched envs, replay buffers,
nested keys; ParallelEnv: test_parallel_contract.py) and what each fault does (rate, values,
p=0 identity, bounds)."""

from __future__ import annotations

import doctest
import functools

import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Composite, LazyTensorStorage, ReplayBuffer, Unbounded
from torchrl.envs import Compose, SerialEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs

import sparsevis.transforms.faults
from _ray_mock_env import NUM_RAYS, RayMockEnv, clean_rays
from sparsevis.transforms import RayClip, RayDropout, RaySpikes

BATCH_SHAPES = [(), (4,), (4, 3)]
FAULTS = {
    "dropout": lambda p, **kw: RayDropout(p, **kw),
    "spikes": lambda p, **kw: RaySpikes(p, 0.2, 0.4, **kw),
}


def clipped(step) -> torch.Tensor:
    return RayClip()._apply_transform(clean_rays(torch.as_tensor(step)))


def faulty(out: torch.Tensor, clean: torch.Tensor) -> torch.Tensor:
    return out != clean


def const_td(batch_size, value=4.0) -> TensorDict:
    return TensorDict(rays=torch.full((*batch_size, NUM_RAYS), value), batch_size=batch_size)


def _mock_with(kind: str):  # module level: SerialEnv's factory
    return TransformedEnv(RayMockEnv(max_steps=50), Compose(RayClip(), FAULTS[kind](0.3)))


@pytest.mark.parametrize("kind", sorted(FAULTS))
class TestStepFaults:
    @pytest.mark.parametrize("batch_size", BATCH_SHAPES)
    def test_single_trans_env_check(self, kind, batch_size, seeded):
        env = TransformedEnv(RayMockEnv(batch_size=batch_size), Compose(RayClip(), FAULTS[kind](0.3)))
        check_env_specs(env)
        spec = env.observation_spec["rays"]
        r = env.rollout(3)
        assert all(spec.is_in(r[..., t]["rays"]) for t in range(3))  # the widened bounds hold every fault

    def test_serial_and_trans_serial_env_check(self, kind, seeded):
        check_env_specs(SerialEnv(2, functools.partial(_mock_with, kind)))
        env = TransformedEnv(
            SerialEnv(2, functools.partial(RayMockEnv, max_steps=50)), Compose(RayClip(), FAULTS[kind](0.3))
        )
        check_env_specs(env)
        r = env.rollout(10)
        assert not torch.equal(
            faulty(r["rays"][0], clipped(torch.arange(10))), faulty(r["rays"][1], clipped(torch.arange(10)))
        )

    # -- what the fault does ---------------------------------------------------------------
    def test_rate_and_values(self, kind, seeded):
        t = FAULTS[kind](0.25, fill=8.0) if kind == "dropout" else FAULTS[kind](0.25)
        out = t(const_td((4000,)))["rays"]
        hit = out != 4.0
        assert hit.float().mean().item() == pytest.approx(0.25, abs=0.01)
        if kind == "dropout":
            assert (out[hit] == 8.0).all()
        else:
            assert (out[hit] >= 0.2).all() and (out[hit] <= 0.4).all()
            assert out[hit].mean().item() == pytest.approx(0.3, abs=0.005)  # uniform in [0.2, 0.4]

    def test_p_zero_and_disabled_are_the_identity(self, kind):
        td = TensorDict(rays=clean_rays(torch.arange(5)), batch_size=[5])
        state = torch.get_rng_state()
        assert torch.equal(FAULTS[kind](0.0, **_fill(kind))(td.clone())["rays"], td["rays"])
        assert torch.equal(torch.get_rng_state(), state)  # no random number drawn
        assert torch.equal(FAULTS[kind](1.0, enabled=False, **_fill(kind))(td.clone())["rays"], td["rays"])

    def test_private_generators_per_row(self, kind):
        def run(n):
            gens = [torch.Generator().manual_seed(i) for i in range(n)]
            return FAULTS[kind](0.5, generator=gens, **_fill(kind))(const_td((n,)))["rays"]

        assert torch.equal(run(3)[:2], run(2))  # a row's faults do not depend on its batch

    # -- contract without env ----------------------------------------------------------------
    def test_nested_keys_and_out_keys(self, kind, seeded):
        td = TensorDict({("sensor", "rays"): torch.full((8, NUM_RAYS), 4.0)}, batch_size=[8])
        t = FAULTS[kind](1.0, in_keys=[("sensor", "rays")], out_keys=[("sensor", "faulty")], **_fill(kind))
        out = t(td)
        assert (out["sensor", "rays"] == 4.0).all() and (out["sensor", "faulty"] != 4.0).all()

    def test_transform_rb(self, kind, seeded):
        rb = ReplayBuffer(storage=LazyTensorStorage(32), transform=FAULTS[kind](0.5, **_fill(kind)), batch_size=32)
        rb.extend(const_td((32,)))
        assert (rb.sample()["rays"] != 4.0).any()
        assert (rb.storage[:]["rays"] == 4.0).all()  # stored data stays clean

    def test_doctests(self, kind):
        result = doctest.testmod(sparsevis.transforms.faults)
        assert result.attempted > 0 and result.failed == 0


def _fill(kind: str) -> dict:
    return {"fill": 8.0} if kind == "dropout" else {}


def test_dropout_fills_with_the_sensors_maximum_range():
    spec = RayDropout(0.5).transform_observation_spec(Composite(rays=Bounded(0.1, 8.0, shape=(NUM_RAYS,))))
    assert spec["rays"].space.high.max().item() == 8.0
    env = TransformedEnv(RayMockEnv(), Compose(RayClip(low=0.1, high=6.0), RayDropout(1.0)))
    assert (env.reset()["rays"] == 6.0).all()  # no echo reads as the maximum range


def test_dropout_without_a_range_is_refused_naming_fill():
    with pytest.raises(ValueError, match="RayDropout.fill=None .* input spec is unbounded; give fill="):
        RayDropout(0.5).transform_observation_spec(Composite(rays=Unbounded(shape=(NUM_RAYS,))))
    with pytest.raises(ValueError, match="RayDropout.fill=None .* give fill="):
        RayDropout(0.5)(const_td((2,)))


def test_spikes_widen_the_spec_to_their_range():
    spec = RaySpikes(0.1, 0.05, 9.0).transform_observation_spec(Composite(rays=Bounded(0.1, 8.0, shape=(NUM_RAYS,))))
    assert spec["rays"].space.low.min().item() == pytest.approx(0.05)
    assert spec["rays"].space.high.max().item() == pytest.approx(9.0)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: RayDropout(1.5), r"RayDropout\.p=1\.5 must be"),
        (lambda: RayDropout(0.1, fill=float("nan")), r"RayDropout\.fill=nan must be a finite number"),
        (lambda: RaySpikes(0.1, 0.5, 0.2), "low must be strictly lower than high"),
        (lambda: RaySpikes(-0.1, 0.1, 0.2), r"RaySpikes\.p=-0\.1 must be"),
        (lambda: RaySpikes(0.1, 0.1, 0.2, enabled=1), r"RaySpikes\.enabled=1 must be a bool"),
    ],
)
def test_bad_arguments_are_refused_by_name(make, match):
    with pytest.raises(ValueError, match=match):
        make()
