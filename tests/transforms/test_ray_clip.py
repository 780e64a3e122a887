"""RayClip: TorchRL TransformBase contract + sensor-range facts."""

from __future__ import annotations

import functools

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.data import Bounded, Composite, LazyTensorStorage, ReplayBuffer, Unbounded
from torchrl.envs import Compose, SerialEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs

from _ray_mock_env import NUM_RAYS, RayMockEnv, clean_rays
from sparsevis.transforms import RayClip

BATCH_SHAPES = [(), (4,), (4, 3)]


def raw_td(batch_size=(), nan=True) -> TensorDict:
    return TensorDict(rays=clean_rays(torch.zeros(batch_size), nan=nan), batch_size=batch_size)


def expected_clipped(batch_size=()) -> torch.Tensor:
    # ray 1 (0.05) -> 0.1; rays 2-8 unchanged; ray 9 NaN (no hit) -> 8; ray 10 (9.0) -> 8; ray 11 inf -> 8
    row = torch.tensor([0.1, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 8.0, 8.0, 8.0])
    return row.expand(*batch_size, NUM_RAYS)


def assert_in_range(rays: torch.Tensor, low=0.1, high=8.0):
    assert torch.isfinite(rays).all()
    assert (rays >= torch.tensor(low)).all() and (rays <= torch.tensor(high)).all()


class TestRayClip:
    # -- env checks -------------------------------------------------------------------
    @pytest.mark.parametrize("batch_size", BATCH_SHAPES)
    def test_single_trans_env_check(self, batch_size):
        env = TransformedEnv(RayMockEnv(batch_size=batch_size, nan=True), RayClip())
        check_env_specs(env)
        spec = env.observation_spec["rays"]
        assert isinstance(spec, Bounded)
        assert spec.shape == torch.Size((*batch_size, NUM_RAYS))
        rollout = env.rollout(3)
        assert spec.is_in(rollout["rays"][..., 0, :])
        assert_in_range(rollout["rays"])
        assert_in_range(rollout["next", "rays"])

    def test_serial_trans_env_check(self):
        env = SerialEnv(2, lambda: TransformedEnv(RayMockEnv(nan=True), RayClip()))
        check_env_specs(env)
        assert isinstance(env.observation_spec["rays"], Bounded)
        r = env.rollout(3)
        assert_in_range(r["rays"])
        assert (r["rays"][..., 10] == 8.0).all()  # no-hit -> max range in every worker

    def test_parallel_trans_env_check(self, penv_inside):
        check_env_specs(penv_inside)
        spec = penv_inside.observation_spec["rays"]
        assert isinstance(spec, Bounded)
        assert spec.space.low.min().item() == pytest.approx(0.1)
        assert spec.space.high.max().item() == pytest.approx(8.0)
        r = penv_inside.rollout(5)
        assert_in_range(r["rays"])
        # ray 11 (no hit, +inf) reads ~8 m (minus noise) unless randomly ablated to 0.1
        far = r["rays"][..., 10]
        assert ((far == torch.tensor(0.1)) | (far > 7.5)).all()

    def test_trans_serial_env_check(self):
        env = TransformedEnv(SerialEnv(2, functools.partial(RayMockEnv, nan=True)), RayClip())
        check_env_specs(env)
        r = env.rollout(3)
        torch.testing.assert_close(r["rays"][:, 0], expected_clipped((2,)))

    def test_trans_parallel_env_check(self, penv_outside):
        check_env_specs(penv_outside)
        assert isinstance(penv_outside.observation_spec["rays"], Bounded)
        r = penv_outside.rollout(5)
        assert_in_range(r["rays"])
        assert_in_range(r["next", "rays"])

    # -- no env --------------------------------------------------------------------------
    @pytest.mark.parametrize("batch_size", BATCH_SHAPES)
    def test_transform_no_env(self, batch_size):
        out = RayClip()(raw_td(batch_size))
        torch.testing.assert_close(out["rays"], expected_clipped(batch_size), rtol=0, atol=0)
        # _call (the env path) gives the same result as forward
        out_call = RayClip()._call(raw_td(batch_size))
        assert torch.equal(out_call["rays"], out["rays"])

    def test_transform_compose(self):
        t = Compose(RayClip(), RayClip(low=1.0, high=2.0))
        out = t(raw_td((4,)))["rays"]
        assert out.min().item() == 1.0 and out.max().item() == 2.0
        spec = t.transform_observation_spec(Composite(rays=Unbounded((4, NUM_RAYS)), shape=(4,)))["rays"]
        assert spec.space.low.min().item() == 1.0 and spec.space.high.max().item() == 2.0

    def test_transform_env(self):
        env = TransformedEnv(RayMockEnv(nan=True), RayClip())
        td = env.reset()
        torch.testing.assert_close(td["rays"], expected_clipped())  # first obs of the episode
        td = env.rand_step(td)
        expected = clean_rays(torch.tensor(1), nan=True)
        expected = torch.where(expected.isnan(), 8.0, expected).clamp(0.1, 8.0)
        torch.testing.assert_close(td["next", "rays"], expected)

    def test_transform_model(self):
        torch.manual_seed(0)
        linear = TensorDictModule(nn.Linear(NUM_RAYS, 2), in_keys=["rays"], out_keys=["features"])
        raw = linear(raw_td((4,)))["features"]
        assert not torch.isfinite(raw).all()  # inf/NaN rays poison an unclipped network input
        model = nn.Sequential(RayClip(), linear)
        out = model(raw_td((4,)))
        assert torch.isfinite(out["features"]).all()
        torch.testing.assert_close(out["rays"], expected_clipped((4,)))

    def test_transform_rb(self):
        rb = ReplayBuffer(storage=LazyTensorStorage(16), transform=RayClip(), batch_size=8)
        rb.extend(raw_td((16,)))
        sample = rb.sample()
        torch.testing.assert_close(sample["rays"], expected_clipped((8,)))
        stored = rb.storage[:]  # storage keeps the raw measurement (the transform acts on samples)
        assert torch.isinf(stored["rays"][:, 10]).all()

    def test_transform_inverse(self):
        t = RayClip()
        assert t.in_keys_inv == []
        td = raw_td((3,))
        out = t.inv(td)
        torch.testing.assert_close(out["rays"], td["rays"], equal_nan=True)

    # -- specifics -------------------------------------------------------------------------
    @pytest.mark.parametrize("dtype", [torch.float32, torch.float64])
    def test_spec_exact_bounds(self, dtype):
        t = RayClip(low=0.2, high=7.9)
        spec = t.transform_observation_spec(Composite(rays=Unbounded((NUM_RAYS,), dtype=dtype)))["rays"]
        assert isinstance(spec, Bounded) and spec.dtype == dtype
        assert (spec.space.low == torch.tensor(0.2).to(dtype)).all()
        assert (spec.space.high == torch.tensor(7.9).to(dtype)).all()
        out = t(TensorDict(rays=clean_rays(torch.tensor(0)).to(dtype)))["rays"]
        assert out.dtype == dtype and spec.is_in(out)
        assert out[10] == spec.space.high[10]  # no-hit == max range, exactly

    def test_no_hit_maps_to_max_range(self):
        td = TensorDict(rays=torch.tensor([float("inf"), float("nan"), -float("inf"), 3.0]))
        out = RayClip(low=0.3, high=5.0)(td)["rays"]
        assert out.tolist() == pytest.approx([5.0, 5.0, 0.3, 3.0])

    def test_out_keys_and_nested_keys(self):
        t = RayClip(in_keys=[("robot", "rays")], out_keys=[("robot", "rays_clipped")])
        td = TensorDict(robot=TensorDict(rays=clean_rays(torch.zeros(2)), batch_size=[2]), batch_size=[2])
        out = t(td)
        assert torch.isinf(out["robot", "rays"][:, 10]).all()  # input kept
        assert (out["robot", "rays_clipped"][:, 10] == 8.0).all()
        spec = t.transform_observation_spec(Composite(robot=Composite(rays=Unbounded((NUM_RAYS,)))))
        assert isinstance(spec["robot", "rays_clipped"], Bounded)
        assert isinstance(spec["robot", "rays"], Unbounded)

    def test_state_dict_holds_bounds(self):
        sd = RayClip(low=0.2, high=6.0).state_dict()
        assert sd["low"].item() == pytest.approx(0.2) and sd["high"].item() == pytest.approx(6.0)

    @pytest.mark.parametrize(
        "kwargs, error, match",
        [
            (
                dict(low=8.0, high=0.1),
                ValueError,
                r"strictly lower than high, got RayClip\.low=8\.0 and RayClip\.high=0\.1",
            ),
            (dict(low=1.0, high=1.0), ValueError, r"RayClip\.low=1\.0 and RayClip\.high=1\.0"),
            (dict(low=0.1, high=float("inf")), ValueError, r"RayClip\.high=inf must be a finite number"),
            (dict(low=float("nan")), ValueError, r"RayClip\.low=nan must be a finite number"),
            (dict(low="0.1"), ValueError, r"RayClip\.low='0\.1' must be a finite number"),
            (dict(high=True), ValueError, r"RayClip\.high=True must be a finite number"),
            (dict(high=torch.tensor(float("nan"))), ValueError, r"RayClip\.high=nan must be a finite number"),
            (
                dict(in_keys=["a", "b"], out_keys=["c"]),
                ValueError,
                r"same length, got RayClip\.in_keys=\['a', 'b'\] and RayClip\.out_keys=\['c'\]",
            ),
        ],
    )
    def test_bad_input(self, kwargs, error, match):
        with pytest.raises(error, match=match):
            RayClip(**kwargs)

    def test_integer_spec_refused(self):
        spec = Composite(rays=Unbounded((NUM_RAYS,), dtype=torch.int64))
        with pytest.raises(ValueError, match=r"RayClip observation\.dtype=torch\.int64 must be a floating-point dtype"):
            RayClip().transform_observation_spec(spec)
