"""sensor_pipeline: config mapping, order, validation; docstring and docs examples."""

from __future__ import annotations

import doctest
import re
from pathlib import Path

import pytest
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import Compose, TransformedEnv
from torchrl.envs.utils import check_env_specs

import sparsevis.transforms.ablation
import sparsevis.transforms.clip
import sparsevis.transforms.noise
import sparsevis.transforms.pipeline
from _ray_mock_env import NUM_RAYS, RayMockEnv, clean_rays
from sparsevis.transforms import DEFAULT_SENSOR_CONFIG, RayAblation, RayClip, RayNoise, sensor_pipeline

DOCS = Path(__file__).resolve().parents[2] / "docs" / "transforms.md"

PAPER_CFG = {
    "ray_key": "rays",
    "clip": {"low": 0.1, "high": 8.0},
    "noise": {"std": 0.03, "reclip": True},
    "ablation": {"rays": [8, 9, 10, 11], "fill": None, "p": 0.0, "resample": "episode"},
}


def names(pipe: Compose) -> list[str]:
    return [type(t).__name__ for t in pipe]


def test_defaults_are_clip_only():
    pipe = sensor_pipeline()
    assert isinstance(pipe, Compose) and names(pipe) == ["RayClip"]
    assert pipe[0].in_keys == ["rays"]
    assert pipe[0].low.item() == pytest.approx(0.1) and pipe[0].high.item() == pytest.approx(8.0)
    assert DEFAULT_SENSOR_CONFIG["noise"]["std"] == 0.0  # the factory did not mutate the defaults


def test_paper_chain_order_and_wiring():
    pipe = sensor_pipeline(PAPER_CFG)
    assert names(pipe) == ["RayClip", "RayNoise", "RayAblation"]
    noise, abl = pipe[1], pipe[2]
    assert noise.std.item() == pytest.approx(0.03)
    assert noise.clip == pytest.approx((0.1, 8.0))  # re-clip to the clip range
    assert abl.ray_numbers == [8, 9, 10, 11]
    assert abl.fill.item() == pytest.approx(0.1)  # fill: null -> clip.low


def test_order_ablated_rays_are_exact_and_others_noisy(seeded):
    pipe = sensor_pipeline(PAPER_CFG)
    td = TensorDict(rays=clean_rays(torch.zeros(200)), batch_size=[200])
    out = pipe(td)["rays"]
    assert (out[:, 7:] == torch.tensor(0.1)).all()  # ablation after noise: exactly the fill
    assert (out[:, 1:7] != clean_rays(torch.tensor(0))[1:7]).all()  # noise on the others
    assert ((out >= torch.tensor(0.1)) & (out <= 8.0)).all()  # re-clipped


@pytest.mark.parametrize("batch_size", [(), (4,), (4, 3)])
def test_env_check_and_spec(batch_size, seeded):
    env = TransformedEnv(RayMockEnv(batch_size=batch_size, nan=True), sensor_pipeline(PAPER_CFG))
    check_env_specs(env)
    spec = env.observation_spec["rays"]
    assert isinstance(spec, Bounded)
    r = env.rollout(3)
    assert spec.is_in(r["rays"][..., 0, :]) and spec.is_in(r["next", "rays"][..., -1, :])


def test_dictconfig_equivalent_to_dict():
    a = sensor_pipeline(OmegaConf.create(PAPER_CFG))
    b = sensor_pipeline(PAPER_CFG)
    assert names(a) == names(b)
    assert repr(a[2]) == repr(b[2]) and repr(a[1]) == repr(b[1])


def test_kwargs_merge_into_sections():
    pipe = sensor_pipeline({"noise": {"std": 0.05, "reclip": False}}, noise={"std": 0.11})
    noise = pipe[1]
    assert noise.std.item() == pytest.approx(0.11) and noise.clip is None  # reclip kept from cfg
    spec = pipe.transform_observation_spec(Composite(rays=Unbounded((NUM_RAYS,))))["rays"]
    assert isinstance(spec, Unbounded)


def test_optional_parts():
    assert names(sensor_pipeline(noise={"std": [0.0] * NUM_RAYS})) == ["RayClip"]
    assert names(sensor_pipeline(noise={"std": [0.0] * 10 + [0.1]})) == ["RayClip", "RayNoise"]
    assert names(sensor_pipeline(ablation={"p": 0.1})) == ["RayClip", "RayAblation"]
    pipe = sensor_pipeline(ablation={"mask": [True] + [False] * 10, "fill": 0.0, "resample": "step"})
    assert pipe[1].ray_numbers == [1] and pipe[1].fill.item() == 0.0 and pipe[1].resample == "step"
    assert sensor_pipeline(noise={"std": 0.1, "enabled": False})[1].enabled is False


def test_custom_and_nested_ray_key():
    pipe = sensor_pipeline(ray_key=["robot", "rays"], noise={"std": 0.01}, ablation={"rays": [1]})
    assert all(t.in_keys == [("robot", "rays")] for t in pipe)
    td = TensorDict(robot=TensorDict(rays=clean_rays(torch.zeros(2)), batch_size=[2]), batch_size=[2])
    out = pipe(td)["robot", "rays"]
    assert (out[:, 0] == torch.tensor(0.1)).all() and torch.isfinite(out).all()


@pytest.mark.parametrize(
    "cfg, match",
    [
        ({"nosie": {"std": 0.1}}, r"transforms\.nosie=\{'std': 0\.1\}: Key 'nosie' not in .*did you mean 'noise'"),
        (
            {"noise": {"sigma": 0.1}},
            r"transforms\.noise\.sigma=0\.1: Key 'sigma' not in .*allowed: enabled, reclip, std",
        ),
        ({"clip": {"low": 0.1, "max": 8.0}}, r"transforms\.clip\.max=8\.0: Key 'max' not in"),
        ({"ablation": {"ray": [8]}}, r"transforms\.ablation\.ray=\[8\]: Key 'ray' not in"),
    ],
)
def test_unknown_keys(cfg, match):
    with pytest.raises(ValueError, match=match):
        sensor_pipeline(cfg)
    with pytest.raises(ValueError, match=match):
        sensor_pipeline(OmegaConf.create(cfg))


def test_unknown_kwarg():
    with pytest.raises(ValueError, match=r"transforms\.std=0\.1: Key 'std' not in"):
        sensor_pipeline(std=0.1)


@pytest.mark.parametrize(
    "cfg, error, match",
    [
        ({"noise": {"std": -0.05}}, ValueError, r"RayNoise\.std=-0\.05 must be a finite number >= 0"),
        ({"clip": {"low": 8.0, "high": 0.1}}, ValueError, r"RayClip\.low=8\.0 and RayClip\.high=0\.1"),
        ({"ablation": {"p": 1.2}}, ValueError, r"RayAblation\.p=1\.2 must be in \[0, 1\]"),
        ({"ablation": {"rays": [0]}}, ValueError, r"RayAblation\.rays=\[0\] must be 1-based ray numbers"),
        ({"ablation": {"rays": [8], "mask": [True] * 11}}, ValueError, r"not both"),
        ({"ablation": {"resample": "never"}}, ValueError, r"RayAblation\.resample='never' must be one of"),
        # the schema's (sparsevis/schema/transforms.py) type errors; OmegaConf reads 'yes' as true
        (
            {"noise": {"std": 0.1, "reclip": "maybe"}},
            ValueError,
            r"transforms\.noise\.reclip='maybe': .*not a valid bool",
        ),
        ({"noise": 0.1}, ValueError, r"float is not a subclass of NoiseConfig\. value: 0\.1"),
    ],
)
def test_bad_values_raise(cfg, error, match):
    with pytest.raises(error, match=match):
        sensor_pipeline(cfg)


def test_p_out_of_range_raises_even_without_selected_rays():
    with pytest.raises(ValueError, match=r"p=-0\.5"):
        sensor_pipeline(ablation={"p": -0.5})


def test_pipeline_ablation_mask_length_checked_in_env():
    env = TransformedEnv(RayMockEnv(), sensor_pipeline(ablation={"mask": [True] * 5}))
    with pytest.raises(
        ValueError, match=r"mask has 5 values but the ray observation has 11 rays .* RayAblation observation\.shape="
    ):
        env.observation_spec


def test_sensor_faults_join_the_chain_after_the_noise_and_before_the_ablation(seeded):
    pipe = sensor_pipeline(noise={"std": 0.02}, spikes={"p": 0.1}, dropout={"p": 0.2}, ablation={"rays": [1]})
    assert [type(t).__name__ for t in pipe] == ["RayClip", "RayNoise", "RaySpikes", "RayDropout", "RayAblation"]
    assert pipe[3].fill.item() == 8.0  # no echo reads as clip.high by default
    out = pipe(TensorDict(rays=torch.full((2000, 11), 3.0), batch_size=[2000]))["rays"]
    assert (out[:, 1:] == 8.0).float().mean().item() == pytest.approx(0.2, abs=0.01)
    assert (out[:, 0] == 0.1).all()  # the ablated ray stays exactly the fill
    off = sensor_pipeline(spikes={"p": 0.0}, dropout={"p": 0.0})
    assert [type(t).__name__ for t in off] == ["RayClip"]  # the paper's sensor: no fault


# -- documentation -----------------------------------------------------------------------
@pytest.mark.parametrize(
    "module",
    [
        sparsevis.transforms.clip,
        sparsevis.transforms.noise,
        sparsevis.transforms.ablation,
        sparsevis.transforms.faults,
        sparsevis.transforms.pipeline,
    ],
)
def test_docstring_examples(module):
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0
    assert result.failed == 0


def test_public_classes_have_examples():
    for obj in (RayClip, RayNoise, RayAblation, sensor_pipeline):
        assert "Examples:" in obj.__doc__ and ">>>" in obj.__doc__


def test_docs_examples_run(capsys):
    blocks = re.findall(r"```python\n(.*?)```", DOCS.read_text(), flags=re.S)
    assert len(blocks) >= 5
    namespace: dict = {"__name__": "docs_transforms"}
    for block in blocks:
        exec(compile(block, str(DOCS), "exec"), namespace)  # each block asserts its own claims
    assert "BoundedContinuous" in capsys.readouterr().out


def test_a_checked_transforms_config_is_taken_as_it_is_and_builds_the_mappings_chain():
    """A run's ``settings.transforms`` (a ``TransformsConfig``) goes in without a conversion to a
    mapping; keywords over it are merged and checked as over a mapping."""
    from sparsevis.schema import TransformsConfig, typed

    settings = typed(TransformsConfig, PAPER_CFG, "transforms")
    from_settings, from_mapping = sensor_pipeline(settings), sensor_pipeline(PAPER_CFG)
    assert names(from_settings) == names(from_mapping) == ["RayClip", "RayNoise", "RayAblation"]
    assert from_settings[1].std.item() == from_mapping[1].std.item() == pytest.approx(0.03)
    assert from_settings[2].ray_numbers == from_mapping[2].ray_numbers == [8, 9, 10, 11]
    assert sensor_pipeline(settings, noise={"std": 0.0})[1].ray_numbers == [8, 9, 10, 11]  # noise off, ablation kept
    with pytest.raises(ValueError, match=r"transforms\.noise\.stdd"):
        sensor_pipeline(settings, noise={"stdd": 0.1})
