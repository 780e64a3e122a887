"""RayAblation: TorchRL TransformBase contract + fixed/random ablation facts."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from tensordict import TensorDict
from tensordict.nn import TensorDictModule
from torch import nn
from torchrl.data import Bounded, Composite, LazyTensorStorage, ReplayBuffer, Unbounded
from torchrl.envs import Compose, SerialEnv, TransformedEnv
from torchrl.envs.utils import check_env_specs

from _ray_mock_env import ABLATED_RAY, NUM_RAYS, RayMockEnv, clean_rays
from sparsevis.transforms import RayAblation, RayClip

BATCH_SHAPES = [(), (4,), (4, 3)]
FORWARD = [8, 9, 10, 11]  # the paper's "8th-11th rays", 1-based


def rays_td(batch_size=(), value=None) -> TensorDict:
    """Ray i (1-based) reads i metres: every ray is distinguishable from the 0.1 m fill."""
    rays = torch.arange(1.0, NUM_RAYS + 1).expand(*batch_size, NUM_RAYS).clone()
    if value is not None:
        rays.fill_(value)
    return TensorDict(rays=rays, batch_size=batch_size)


def ablated(rays: torch.Tensor, fill=0.1) -> torch.Tensor:
    return rays == torch.tensor(fill, dtype=rays.dtype)


#: What a refused ray selection is told it must be.
RAYS = r" must be 1-based ray numbers .* \(a boolean mask is passed as mask=\)"
MASK = r" must be booleans \(True = ablated\), one per ray, .* \(1-based ray numbers are passed as rays=\)"


class TestRayAblation:
    # -- env checks -------------------------------------------------------------------
    @pytest.mark.parametrize("batch_size", BATCH_SHAPES)
    def test_single_trans_env_check(self, batch_size):
        env = TransformedEnv(RayMockEnv(batch_size=batch_size), Compose(RayClip(), RayAblation(FORWARD)))
        check_env_specs(env)
        spec = env.observation_spec["rays"]
        assert isinstance(spec, Bounded) and spec.space.low.min().item() == pytest.approx(0.1)
        r = env.rollout(3)
        assert (r["rays"][..., 7:] == torch.tensor(0.1)).all()  # reset obs included
        assert (r["next", "rays"][..., 7:] == torch.tensor(0.1)).all()
        assert (r["rays"][..., 1:7] > 0.1).all()

    def test_serial_trans_env_check(self, seeded):
        env = SerialEnv(2, lambda: TransformedEnv(RayMockEnv(), Compose(RayClip(), RayAblation([3], p=0.5))))
        check_env_specs(env)
        r = env.rollout(4)
        mask = ablated(r["rays"])
        assert mask[..., 2].all()
        mask = mask.clone()
        mask[..., 0] = False  # ray 1 reads 0.05 -> clipped to 0.1 anyway
        assert (mask == mask[:, :1]).all()  # one random mask per episode ...
        assert not torch.equal(mask[0], mask[1])  # ... and per worker

    def test_parallel_trans_env_check(self, penv_inside):
        check_env_specs(penv_inside)
        penv_inside.set_seed(0)
        r = penv_inside.rollout(6)
        mask = ablated(r["rays"])
        assert mask[..., ABLATED_RAY - 1].all()  # fixed ray 8 in every worker, every step
        mask[..., 0] = False
        assert (mask == mask[:, :1]).all()  # per-episode random masks survive the steps
        penv_inside.set_seed(0)
        assert torch.equal(ablated(penv_inside.rollout(6)["rays"])[..., 1:], mask[..., 1:])  # seeded

    def test_trans_serial_env_check(self):
        env = TransformedEnv(SerialEnv(2, RayMockEnv), RayAblation(mask=[True] + [False] * 10, fill=-1.0))
        check_env_specs(env)
        r = env.rollout(3)
        assert (r["rays"][..., 0] == -1.0).all()
        assert torch.equal(r["rays"][..., 1:], clean_rays(torch.arange(3))[..., 1:].expand(2, 3, 10))

    def test_trans_parallel_env_check(self, penv_outside):
        check_env_specs(penv_outside)
        r = penv_outside.rollout(5)
        assert ablated(r["rays"])[..., ABLATED_RAY - 1].all()
        assert ablated(r["next", "rays"])[..., ABLATED_RAY - 1].all()

    # -- fixed ablation ------------------------------------------------------------------
    @pytest.mark.parametrize("batch_size", BATCH_SHAPES)
    def test_transform_no_env(self, batch_size):
        td = rays_td(batch_size)
        out = RayAblation(FORWARD)(td.clone())["rays"]
        assert (out[..., 7:11] == torch.tensor(0.1)).all()  # 1-based 8-11 -> indices 7-10
        assert torch.equal(out[..., :7], td["rays"][..., :7])  # nothing else touched
        assert ablated(out).sum().item() == 4 * math.prod(batch_size)

    @pytest.mark.parametrize("ray", range(1, NUM_RAYS + 1))
    def test_each_single_ray(self, ray):
        out = RayAblation(ray)(rays_td())["rays"]
        assert ablated(out).nonzero().flatten().tolist() == [ray - 1]

    def test_mask_equivalent_to_ray_numbers(self):
        mask = torch.zeros(NUM_RAYS, dtype=torch.bool)
        mask[7:] = True
        by_mask = RayAblation(mask=mask)
        assert by_mask.ray_numbers == FORWARD
        assert torch.equal(by_mask(rays_td((3,)))["rays"], RayAblation(FORWARD)(rays_td((3,)))["rays"])
        assert RayAblation(mask=np.array([False] * 10 + [True]).tolist()).ray_numbers == [11]
        assert RayAblation(torch.tensor([11, 8])).ray_numbers == [8, 11]

    def test_custom_fill_and_spec(self):
        t = Compose(RayClip(), RayAblation([1], fill=0.0))
        out = t(rays_td((2,)))["rays"]
        assert (out[:, 0] == 0.0).all()
        spec = t.transform_observation_spec(Composite(rays=Unbounded((NUM_RAYS,))))["rays"]
        assert isinstance(spec, Bounded)
        assert spec.space.low.min().item() == 0.0 and spec.space.high.max().item() == pytest.approx(8.0)
        assert spec.is_in(out[0])
        # default fill = the clip minimum: the RayClip spec is kept as is
        spec = Compose(RayClip(), RayAblation([1])).transform_observation_spec(Composite(rays=Unbounded((NUM_RAYS,))))[
            "rays"
        ]
        assert spec.space.low.min().item() == pytest.approx(0.1)
        # an unbounded input stays unbounded
        spec = RayAblation([1]).transform_observation_spec(Composite(rays=Unbounded((NUM_RAYS,))))["rays"]
        assert isinstance(spec, Unbounded)

    def test_empty_ablation_is_identity(self):
        td = rays_td((2,))
        assert torch.equal(RayAblation()(td.clone())["rays"], td["rays"])

    # -- random ablation ---------------------------------------------------------------------
    @pytest.mark.parametrize("p", [0.05, 0.3, 0.9])
    def test_random_rate(self, p, seeded):
        out = RayAblation(p=p)(rays_td((20_000,)))["rays"]
        mask = ablated(out).double()
        n = mask.shape[0]
        tol = 4 * math.sqrt(p * (1 - p) / mask.numel())
        assert abs(mask.mean().item() - p) < tol
        per_ray_tol = 4 * math.sqrt(p * (1 - p) / n)
        assert ((mask.mean(0) - p).abs() < per_ray_tol).all()

    def test_random_p_edges(self):
        td = rays_td((5,))
        assert torch.equal(RayAblation(p=0.0)(td.clone())["rays"], td["rays"])
        assert (RayAblation(p=1.0)(td.clone())["rays"] == torch.tensor(0.1)).all()

    def test_random_plus_fixed(self, seeded):
        out = RayAblation([2], p=0.5)(rays_td((1000,)))["rays"]
        mask = ablated(out)
        assert mask[:, 1].all()
        assert abs(mask[:, [0] + list(range(2, 11))].double().mean().item() - 0.5) < 0.03

    def test_resample_episode(self, seeded):
        env = TransformedEnv(RayMockEnv(batch_size=(32,), max_steps=4), RayAblation(p=0.5))
        first = env.rollout(4, break_when_any_done=False)
        mask = ablated(first["rays"])
        assert (mask == mask[:, :1]).all()  # reset obs and every step share one mask
        assert (ablated(first["next", "rays"]) == mask[:, :1]).all()
        second = ablated(env.rollout(4)["rays"])
        assert not torch.equal(second[:, 0], mask[:, 0])  # a new episode draws a new mask

    def test_resample_step(self, seeded):
        env = TransformedEnv(RayMockEnv(batch_size=(32,), max_steps=10), RayAblation(p=0.5, resample="step"))
        r = env.rollout(3)
        masks = ablated(r["next", "rays"])
        assert not torch.equal(masks[:, 0], masks[:, 1])
        assert not torch.equal(masks[:, 1], masks[:, 2])

    def test_partial_reset_keeps_running_episodes(self, seeded):
        env = TransformedEnv(RayMockEnv(batch_size=(8,), max_steps=10), RayAblation(p=0.5))
        td = env.reset()
        before = ablated(td["rays"])
        reset = torch.zeros(8, 1, dtype=torch.bool)
        reset[:4] = True
        td = env.reset(TensorDict(_reset=reset, batch_size=[8]))
        td = env.rand_step(td)
        after = ablated(td["next", "rays"])
        assert torch.equal(after[4:], before[4:])  # running episodes keep their mask
        assert not torch.equal(after[:4], before[:4])  # reset ones draw a new one

    def test_native_autoreset_hook_resamples_only_reset_elements(self, seeded):
        t = RayAblation(p=0.5)
        td = t._call(rays_td((8,)))  # first use draws the episode masks
        before = t._episode_masks["rays"].clone()
        reset = torch.zeros(8, 1, dtype=torch.bool)
        reset[:4] = True
        t._reset_on_native_autoreset(TensorDict(_reset=reset, batch_size=[8]), rays_td((8,)))
        after = t._episode_masks["rays"]
        assert torch.equal(after[4:], before[4:]) and not torch.equal(after[:4], before[:4])
        assert torch.equal(ablated(td["rays"]), before)

    def test_forward_draws_per_call(self, seeded):
        t = RayAblation(p=0.5)
        a, b = ablated(t(rays_td((16,)))["rays"]), ablated(t(rays_td((16,)))["rays"])
        assert not torch.equal(a, b)
        assert t._episode_masks == {}  # forward (replay buffers) leaves episode state alone

    def test_private_generator_reproducible(self):
        a = RayAblation(p=0.5, generator=torch.Generator().manual_seed(1))(rays_td((16,)))["rays"]
        b = RayAblation(p=0.5, generator=torch.Generator().manual_seed(1))(rays_td((16,)))["rays"]
        assert torch.equal(a, b)

    # -- contract ---------------------------------------------------------------------------
    def test_transform_compose(self):
        t = Compose(RayAblation([1]), RayAblation([11], fill=9.5))
        out = t(rays_td((2,)))["rays"]
        assert (out[:, 0] == torch.tensor(0.1)).all() and (out[:, 10] == 9.5).all()
        assert torch.equal(out[:, 1:10], rays_td((2,))["rays"][:, 1:10])

    def test_transform_env(self):
        env = TransformedEnv(RayMockEnv(), RayAblation(FORWARD, fill=0.25))
        td = env.reset()
        assert (td["rays"][7:] == 0.25).all()
        td = env.rand_step(td)
        expected = clean_rays(torch.tensor(1))
        expected[7:] = 0.25
        assert torch.equal(td["next", "rays"], expected)

    def test_transform_model(self):
        linear = TensorDictModule(nn.Linear(NUM_RAYS, 1, bias=False), in_keys=["rays"], out_keys=["v"])
        with torch.no_grad():
            linear.module.weight.zero_()
            linear.module.weight[0, 7:] = 1.0  # the network only looks at the forward rays
        model = nn.Sequential(RayAblation(FORWARD, fill=0.0), linear)
        out = model(rays_td((3,)))
        assert (out["v"] == 0.0).all()

    def test_transform_rb(self):
        rb = ReplayBuffer(storage=LazyTensorStorage(10), transform=RayAblation(FORWARD), batch_size=5)
        rb.extend(rays_td((10,)))
        s = rb.sample()
        assert (s["rays"][:, 7:] == torch.tensor(0.1)).all()
        assert torch.equal(rb.storage[:]["rays"], rays_td((10,))["rays"])  # storage untouched

    def test_transform_inverse(self):
        t = RayAblation(FORWARD)
        assert t.in_keys_inv == []
        td = rays_td((2,))
        assert torch.equal(t.inv(td)["rays"], td["rays"])

    # -- bad input ---------------------------------------------------------------------------
    @pytest.mark.parametrize(
        "args, kwargs, error, match",
        [
            (
                (),
                dict(rays=[8], mask=[True] * 11),
                ValueError,
                r"not both; got RayAblation\.rays=\[8\] and RayAblation\.mask=",
            ),
            (([True, False, True],), {}, ValueError, r"RayAblation\.rays=\[True, False, True\]" + RAYS),
            ((torch.tensor([True, False]),), {}, ValueError, r"RayAblation\.rays=tensor\(\[ True, False\]\)" + RAYS),
            ((True,), {}, ValueError, r"RayAblation\.rays=True" + RAYS),
            (([0, 8],), {}, ValueError, r"RayAblation\.rays=\[0, 8\] must be 1-based ray numbers .* integer >= 1"),
            (([-1],), {}, ValueError, r"RayAblation\.rays=\[-1\]" + RAYS),
            (([8, 8],), {}, ValueError, r"RayAblation\.rays=\[8, 8\] must be 1-based ray numbers .* distinct"),
            (([8.0],), {}, ValueError, r"RayAblation\.rays=\[8\.0\]" + RAYS),
            ((torch.tensor([8.0]),), {}, ValueError, r"RayAblation\.rays=tensor\(\[8\.\]\)" + RAYS),
            (("8",), {}, ValueError, r"RayAblation\.rays='8'" + RAYS),
            ((), dict(mask=[0, 1, 1]), ValueError, r"RayAblation\.mask=\[0, 1, 1\]" + MASK),
            ((), dict(mask=torch.tensor([0, 1])), ValueError, r"RayAblation\.mask=tensor\(\[0, 1\]\)" + MASK),
            ((), dict(mask=[]), ValueError, r"RayAblation\.mask=\[\] must be booleans .* non-empty"),
            ((), dict(p=-0.1), ValueError, r"RayAblation\.p=-0\.1 must be in \[0, 1\]"),
            ((), dict(p=1.5), ValueError, r"RayAblation\.p=1\.5 must be in \[0, 1\]"),
            (
                (),
                dict(resample="episodes"),
                ValueError,
                r"RayAblation\.resample='episodes' must be one of \['episode', 'step'\]",
            ),
            ((), dict(fill=float("nan")), ValueError, r"RayAblation\.fill=nan must be a finite number"),
            ((), dict(fill="low"), ValueError, r"RayAblation\.fill='low' must be a finite number"),
            # the forms each selection takes: a flat tensor, a sequence (and for rays one number)
            ((torch.tensor([[8]]),), {}, ValueError, r"RayAblation\.rays=tensor\(\[\[8\]\]\)" + RAYS),
            ((), dict(mask=torch.tensor(True)), ValueError, r"RayAblation\.mask=tensor\(True\)" + MASK),
            ((), dict(mask=True), ValueError, r"RayAblation\.mask=True" + MASK),
            (
                (),
                dict(mask=torch.tensor([], dtype=torch.bool)),
                ValueError,
                r"RayAblation\.mask=tensor\(\[\], dtype=torch\.bool\)" + MASK,
            ),
            ((), dict(p="0.5"), ValueError, r"RayAblation\.p='0\.5' must be in \[0, 1\]"),
            ((), dict(generator=[]), ValueError, r"RayAblation\.generator=\[\] must be a torch.Generator"),
            ((), dict(in_keys=["a", "b"], out_keys=["c"]), ValueError, r"same length, got RayAblation\.in_keys="),
        ],
    )
    def test_bad_input(self, args, kwargs, error, match):
        with pytest.raises(error, match=match):
            RayAblation(*args, **kwargs)

    def test_ray_number_outside_range(self):
        env = TransformedEnv(RayMockEnv(), RayAblation([8, 12]))
        with pytest.raises(ValueError, match=r"ray number 12 is outside 1\.\.11"):
            env.observation_spec
        with pytest.raises(ValueError, match=r"ray number 12 is outside 1\.\.11"):
            RayAblation([12])(rays_td())
        with pytest.raises(ValueError, match=r"the last dimension of RayAblation observation\.shape=\(11,\)"):
            RayAblation([12])(rays_td())
        with pytest.raises(ValueError, match=r"RayAblation observation\.shape=\(\) must be a shape with at least one"):
            RayAblation([1])(TensorDict(rays=torch.tensor(1.0)))

    def test_mask_length_checked_against_spec(self):
        env = TransformedEnv(RayMockEnv(), RayAblation(mask=[True] * 9))
        with pytest.raises(ValueError, match=r"mask has 9 values but the ray observation has 11 rays"):
            env.observation_spec
        with pytest.raises(ValueError, match=r"mask has 12 values but the ray observation has 11 rays"):
            RayAblation(mask=[False] * 12)(rays_td((2,)))
        with pytest.raises(ValueError, match=r"the last dimension of RayAblation observation\.shape=\(2, 11\)"):
            RayAblation(mask=[False] * 12)(rays_td((2,)))
