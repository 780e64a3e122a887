"""RayNoise: TorchRL TransformBase contract + statistics, seeding, switch-off, spec."""

from __future__ import annotations

import math

import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.data import Bounded, Composite, LazyTensorStorage, ReplayBuffer, Unbounded
from torchrl.envs import Compose, SerialEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs

from _ray_mock_env import ABLATED_RAY, NOISE_STD, NUM_RAYS, RayMockEnv, clean_rays
from sparsevis.transforms import RayAblation, RayClip, RayNoise, set_ray_noise

BATCH_SHAPES = [(), (4,), (4, 3)]
FINITE = slice(1, 9)  # rays 2-9: inside the sensor range, away from the bounds
#: What a refused ``std`` is told it must be.
STD = r" must be a finite number >= 0 \(metres\) or a non-empty 1-D sequence of them \(one per ray\)"


def const_td(batch_size, value=4.0) -> TensorDict:
    return TensorDict(rays=torch.full((*batch_size, NUM_RAYS), value), batch_size=batch_size)


def clean_clipped(step) -> torch.Tensor:
    return RayClip()._apply_transform(clean_rays(torch.as_tensor(step)))


def worker_noise(rollout: TensorDict) -> torch.Tensor:
    """Noise on rays 2-7 (in range, not ablated by the fixture) of a [2, T] rollout of the mock env."""
    steps = torch.arange(rollout.shape[-1])
    clean = clean_clipped(steps)
    rays = rollout["rays"][..., 1 : ABLATED_RAY - 1]
    noise = rays - clean[..., 1 : ABLATED_RAY - 1]
    kept = rays != 0.1  # random ablation (p=0.2) writes exactly 0.1
    return noise, kept


class TestRayNoise:
    # -- env checks -------------------------------------------------------------------
    @pytest.mark.parametrize("batch_size", BATCH_SHAPES)
    def test_single_trans_env_check(self, batch_size, seeded):
        env = TransformedEnv(RayMockEnv(batch_size=batch_size), Compose(RayClip(), RayNoise(0.05)))
        check_env_specs(env)
        assert isinstance(env.observation_spec["rays"], Unbounded)  # no re-clip: honest spec
        td = env.reset()
        noise = td["rays"][..., FINITE] - clean_clipped(torch.zeros(batch_size))[..., FINITE]
        assert (noise != 0).all()  # the first observation of the episode is noisy too
        assert noise.abs().max() < 0.05 * 6

    def test_serial_trans_env_check(self, seeded):
        env = SerialEnv(2, lambda: TransformedEnv(RayMockEnv(), RayNoise(0.05, clip=(0.1, 8.0))))
        check_env_specs(env)
        assert isinstance(env.observation_spec["rays"], Bounded)
        r = env.rollout(3)
        noise = r["rays"][..., FINITE] - clean_clipped(torch.arange(3))[..., FINITE]
        assert not torch.equal(noise[0], noise[1])  # workers draw different noise
        torch.manual_seed(1)
        a = env.rollout(3)["rays"]
        torch.manual_seed(1)
        b = env.rollout(3)["rays"]
        assert torch.equal(a, b)  # reproducible from torch's seed (one process)

    def test_parallel_trans_env_check(self, penv_inside):
        check_env_specs(penv_inside)
        penv_inside.set_seed(7)
        a = penv_inside.rollout(5)
        penv_inside.set_seed(7)
        b = penv_inside.rollout(5)
        assert torch.equal(a["rays"], b["rays"])  # same env seed -> same noise in every worker
        penv_inside.set_seed(8)
        c = penv_inside.rollout(5)
        assert not torch.equal(a["rays"], c["rays"])  # another seed -> other noise
        noise, kept = worker_noise(a)
        both = kept[0] & kept[1]
        assert both.sum() > 10
        assert (noise[0][both] != noise[1][both]).all()  # workers differ (ParallelEnv seeds each one)
        assert noise[kept].abs().max() < NOISE_STD * 6

    def test_parallel_switch_off_inside_workers(self, penv_inside):
        penv_inside.transform.apply(set_ray_noise(enabled=False))
        try:
            r = penv_inside.rollout(4)
            rays = r["rays"][..., : ABLATED_RAY - 1]
            clean = clean_clipped(torch.arange(4))[..., : ABLATED_RAY - 1].expand_as(rays)
            kept = rays != 0.1
            assert torch.equal(rays[kept], clean[kept])  # no noise at all in the workers
        finally:
            penv_inside.transform.apply(set_ray_noise(enabled=True))
        r = penv_inside.rollout(4)
        noise, kept = worker_noise(r)
        assert (noise[kept] != 0).all()

    def test_trans_serial_env_check(self, seeded):
        env = TransformedEnv(SerialEnv(2, RayMockEnv), RayNoise(0.05))
        check_env_specs(env)
        r = env.rollout(3)
        noise = r["rays"][..., FINITE] - clean_rays(torch.arange(3))[..., FINITE]
        assert not torch.equal(noise[0], noise[1])

    def test_trans_parallel_env_check(self, penv_outside):
        check_env_specs(penv_outside)
        assert isinstance(penv_outside.observation_spec["rays"], Bounded)
        torch.manual_seed(3)  # outside the workers the noise comes from this process' RNG
        a = penv_outside.rollout(5)
        torch.manual_seed(3)
        b = penv_outside.rollout(5)
        assert torch.equal(a["rays"], b["rays"])
        noise, kept = worker_noise(a)
        both = kept[0] & kept[1]
        assert (noise[0][both] != noise[1][both]).all()

    # -- statistics ------------------------------------------------------------------------
    @pytest.mark.parametrize("sigma", [0.01, 0.05, 0.15])
    def test_noise_statistics_scalar(self, sigma, seeded):
        td = const_td((10_000,))  # 110 000 samples
        out = RayNoise(sigma)(td.clone())["rays"]
        noise = (out - 4.0).double().reshape(-1)
        n = noise.numel()
        assert n >= 100_000
        assert abs(noise.mean().item()) < 3 * sigma / math.sqrt(n)
        assert abs(noise.std().item() - sigma) < 0.03 * sigma

    def test_noise_statistics_per_ray(self, seeded):
        sigma = torch.linspace(0.01, 0.15, NUM_RAYS)
        td = const_td((100_000,))
        noise = (RayNoise(sigma.tolist())(td)["rays"] - 4.0).double()
        n = noise.shape[0]
        assert (noise.mean(0).abs() < 3 * sigma / math.sqrt(n)).all()
        assert ((noise.std(0) - sigma).abs() < 0.03 * sigma).all()

    # -- seeding ---------------------------------------------------------------------------
    def test_same_seed_same_noise_different_seed_different_noise(self):
        t = RayNoise(0.05)
        torch.manual_seed(10)
        a = t(const_td((64,)))["rays"]
        torch.manual_seed(10)
        b = t(const_td((64,)))["rays"]
        torch.manual_seed(11)
        c = t(const_td((64,)))["rays"]
        assert torch.equal(a, b)
        assert (a != c).all()

    def test_single_env_reproducible_from_seed(self):
        def run(seed):
            env = TransformedEnv(RayMockEnv(), RayNoise(0.05))
            torch.manual_seed(seed)  # TransformedEnv.set_seed seeds the base env only
            env.set_seed(seed)
            return env.rollout(4)["rays"]

        assert torch.equal(run(0), run(0))
        assert not torch.equal(run(0)[:, FINITE], run(1)[:, FINITE])

    def test_private_generator(self):
        g1 = torch.Generator().manual_seed(5)
        g2 = torch.Generator().manual_seed(5)
        state = torch.get_rng_state()
        a = RayNoise(0.05, generator=g1)(const_td((8,)))["rays"]
        b = RayNoise(0.05, generator=g2)(const_td((8,)))["rays"]
        assert torch.equal(a, b) and (a != 4.0).all()
        assert torch.equal(state, torch.get_rng_state())  # the global stream is untouched

    # -- switch off ------------------------------------------------------------------------
    def test_disabled_is_exact_identity(self):
        td = TensorDict(rays=clean_rays(torch.zeros(5), nan=True), batch_size=[5])
        t = RayNoise(0.1, enabled=False)
        state = torch.get_rng_state()
        out = t(td.clone())["rays"]
        torch.testing.assert_close(out, td["rays"], rtol=0, atol=0, equal_nan=True)  # inf/NaN untouched
        assert torch.equal(state, torch.get_rng_state())  # no random numbers drawn
        t.enabled = True
        assert not torch.equal(t(td.clone())["rays"][:, FINITE], td["rays"][:, FINITE])

    def test_disabled_with_reclip_is_identity_on_sensor_output(self):
        clipped = RayClip()(TensorDict(rays=clean_rays(torch.zeros(6), nan=True), batch_size=[6]))
        t = RayNoise(0.1, clip=(0.1, 8.0))
        t.enabled = False
        assert torch.equal(t(clipped.clone())["rays"], clipped["rays"])

    def test_std_zero_is_identity_and_std_is_settable(self):
        t = RayNoise(0.0)
        td = const_td((3,))
        assert torch.equal(t(td.clone())["rays"], td["rays"])
        t.std = 0.2
        assert t.state_dict()["std"].item() == pytest.approx(0.2)
        assert (t(td.clone())["rays"] != 4.0).all()
        t.std = [0.0] * 10 + [0.3]
        out = t(td.clone())["rays"]
        assert (out[:, :10] == 4.0).all() and (out[:, 10] != 4.0).all()

    def test_set_ray_noise_in_compose(self):
        pipe = Compose(RayClip(), RayNoise(0.05), RayAblation([1]))
        pipe.apply(set_ray_noise(std=0.07, enabled=False))
        assert pipe[1].enabled is False and pipe[1].std.item() == pytest.approx(0.07)
        with pytest.raises(ValueError, match=r"set_ray_noise\.std=-1\.0 must be a finite number >= 0"):
            set_ray_noise(std=-1.0)
        with pytest.raises(ValueError, match=r"set_ray_noise\.enabled=1 must be a bool"):
            set_ray_noise(enabled=1)

    # -- contract without env ----------------------------------------------------------------
    @pytest.mark.parametrize("batch_size", BATCH_SHAPES)
    def test_transform_no_env(self, batch_size, seeded):
        out = RayNoise(0.05, clip=(0.1, 8.0))(const_td(batch_size, 8.0))["rays"]
        assert out.shape == (*batch_size, NUM_RAYS)
        assert (out <= 8.0).all() and (out < 8.0).any()  # re-clipped at the top of the range

    def test_transform_compose(self, seeded):
        t = Compose(RayClip(), RayNoise(0.05, clip=(0.1, 8.0)))
        td = TensorDict(rays=clean_rays(torch.zeros(50)), batch_size=[50])
        out = t(td)["rays"]
        assert torch.isfinite(out).all() and (out >= 0.1).all() and (out <= 8.0).all()
        spec = t.transform_observation_spec(Composite(rays=Unbounded((50, NUM_RAYS)), shape=(50,)))["rays"]
        assert isinstance(spec, Bounded) and spec.is_in(out)

    def test_transform_env(self, seeded):
        env = TransformedEnv(RayMockEnv(), RayNoise(0.05))
        td = env.reset()
        assert (td["rays"][FINITE] != clean_rays(torch.tensor(0))[FINITE]).all()
        td = env.rand_step(td)
        assert (td["next", "rays"][FINITE] != clean_rays(torch.tensor(1))[FINITE]).all()
        assert torch.isinf(td["next", "rays"][10])  # no re-clip: inf + noise stays inf

    def test_transform_model(self, seeded):
        linear = TensorDictModule(nn.Linear(NUM_RAYS, 1), in_keys=["rays"], out_keys=["v"])
        model = nn.Sequential(RayNoise(0.05), linear)
        td = const_td((4,))
        a = model(td.clone())["v"]
        model[0].enabled = False
        b = model(td.clone())["v"]
        assert torch.equal(b, linear(td.clone())["v"])
        assert not torch.equal(a, b)

    def test_transform_rb(self, seeded):
        rb = ReplayBuffer(storage=LazyTensorStorage(32), transform=RayNoise(0.05), batch_size=32)
        rb.extend(const_td((32,)))
        s1, s2 = rb.sample(), rb.sample()
        assert (s1["rays"] != 4.0).all()
        assert (rb.storage[:]["rays"] == 4.0).all()  # stored data stays clean
        assert not torch.equal(s1["rays"], s2["rays"])  # fresh noise per sample (augmentation)

    def test_transform_inverse(self):
        t = RayNoise(0.05)
        assert t.in_keys_inv == []
        td = const_td((2,))
        assert torch.equal(t.inv(td)["rays"], td["rays"])

    # -- spec -----------------------------------------------------------------------------
    def test_spec_truthful(self):
        base = Composite(rays=Bounded(low=0.1, high=8.0, shape=(NUM_RAYS,)))
        assert isinstance(RayNoise(0.05).transform_observation_spec(base.clone())["rays"], Unbounded)
        spec = RayNoise(0.05, clip=(0.2, 6.0)).transform_observation_spec(base.clone())["rays"]
        assert isinstance(spec, Bounded)
        assert spec.space.low.min().item() == pytest.approx(0.2)
        assert spec.space.high.max().item() == pytest.approx(6.0)

    # -- bad input -------------------------------------------------------------------------
    @pytest.mark.parametrize(
        "args, kwargs, error, match",
        [
            ((-0.1,), {}, ValueError, r"RayNoise\.std=-0\.1" + STD),
            ((float("nan"),), {}, ValueError, r"RayNoise\.std=nan must be a finite number"),  # inf/nan first
            (([0.05, -0.02],), {}, ValueError, r"RayNoise\.std=\[0\.05, -0\.02\]" + STD),
            (
                (torch.tensor([0.05, float("inf")]),),
                {},
                ValueError,
                r"RayNoise\.std=tensor\(\[0\.0500,    inf\]\)" + STD,
            ),
            (([[0.1]],), {}, ValueError, r"RayNoise\.std=\[\[0\.1\]\]" + STD),
            (([],), {}, ValueError, r"RayNoise\.std=\[\]" + STD),
            ((True,), {}, ValueError, r"RayNoise\.std=True" + STD),
            (("0.1",), {}, ValueError, r"RayNoise\.std='0\.1'" + STD),
            ((0.1,), dict(clip=(8.0, 0.1)), ValueError, r"got RayNoise\.clip\.low=8\.0 and RayNoise\.clip\.high=0\.1"),
            ((0.1,), dict(clip=(0.1,)), ValueError, r"RayNoise\.clip=\(0\.1,\) must be a \(low, high\) pair"),
            ((0.1,), dict(clip=(0.1, "8")), ValueError, r"RayNoise\.clip\.high='8' must be a finite number"),
            ((0.1,), dict(enabled="yes"), ValueError, r"RayNoise\.enabled='yes' must be a bool"),
            ((0.1,), dict(generator=3), ValueError, r"RayNoise\.generator=3 must be a torch.Generator"),
            ((0.1,), dict(in_keys=["a", "b"], out_keys=["c"]), ValueError, r"same length, got RayNoise\.in_keys="),
        ],
    )
    def test_bad_input(self, args, kwargs, error, match):
        with pytest.raises(error, match=match):
            RayNoise(*args, **kwargs)

    def test_bad_std_assignment(self):
        t = RayNoise(0.05)
        with pytest.raises(ValueError, match=r"RayNoise\.std=-2\.0" + STD):
            t.std = -2.0
        assert t.std.item() == pytest.approx(0.05)  # unchanged after a refused assignment

    def test_per_ray_std_length_checked_against_spec(self):
        env = TransformedEnv(RayMockEnv(), RayNoise([0.1, 0.2, 0.3]))
        with pytest.raises(ValueError, match=r"std has 3 values but the ray observation has 11 rays"):
            env.observation_spec
        t = RayNoise(0.1)
        TransformedEnv(RayMockEnv(), t).observation_spec
        with pytest.raises(ValueError, match=r"std has 2 values but the ray observation has 11 rays"):
            t.std = [0.1, 0.2]
        with pytest.raises(ValueError, match=r"std has 3 values .* RayNoise observation\.shape=\(2, 11\)"):
            RayNoise([0.1, 0.2, 0.3])(const_td((2,)))
