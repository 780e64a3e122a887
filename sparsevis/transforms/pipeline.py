"""sensor_pipeline: the paper's sensor chain (clip -> noise -> re-clip -> faults -> ablate), then
the optional ray history, from a config."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from torchrl.envs.transforms import Compose

from sparsevis.schema import TransformsConfig, checked, retyped
from sparsevis.transforms.ablation import RayAblation
from sparsevis.transforms.clip import RayClip
from sparsevis.transforms.episode_faults import RayBias, RayLatency, RayScale, RayStuck
from sparsevis.transforms.faults import RayDropout, RaySpikes
from sparsevis.transforms.history import HISTORY_KEY, RayHistory
from sparsevis.transforms.noise import RayNoise

__all__ = ["DEFAULT_SENSOR_CONFIG", "sensor_pipeline"]

#: The accepted mapping, with its defaults (the paper's noiseless, unablated sensor): the
#: schema's (``sparsevis.schema.TransformsConfig``, equal to conf/transforms/paper.yaml).
DEFAULT_SENSOR_CONFIG: dict[str, Any] = checked(TransformsConfig, {})


def _is_zero_std(std: Any) -> bool:
    if isinstance(std, (int, float)) and not isinstance(std, bool):
        return std == 0
    if (
        isinstance(std, (list, tuple))
        and std
        and all(isinstance(s, (int, float)) and not isinstance(s, bool) for s in std)
    ):
        return all(s == 0 for s in std)
    return False  # anything else: let RayNoise validate it


def sensor_pipeline(
    cfg: TransformsConfig | Mapping[str, Any] | None = None, *, generator: Any = None, **kw: Any
) -> Compose:
    """The paper's sensor model as a :class:`~torchrl.envs.transforms.Compose`: clip to the
    sensor's range (a no-hit ray reads ``clip.high``), noise re-clipped to it, the sensor
    faults, then the ray ablation, each only where its config does something, and last the
    history of what the policy saw (``ray_history``, where ``history.frames`` > 0; the order
    and why: ``docs/transforms.md``).

    Args:
        cfg (TransformsConfig, mapping or DictConfig, optional): the configuration: a checked
            ``TransformsConfig`` (a run's ``settings.transforms``) is used as it is; a mapping
            is merged section by section over :data:`DEFAULT_SENSOR_CONFIG` (its keys:
            ``docs/transforms.md``) and checked.
        generator (torch.Generator or a sequence of them, optional): the private RNG of the
            noise, the faults and the random ablation (a sequence: one per batch row, so that
            every row, e.g. an evaluation episode, draws from its own stream); ``None``:
            torch's global RNG.
        **kw: the same top-level keys, merged over ``cfg`` (a section given here is merged key
            by key, e.g. ``noise={"std": 0.03}`` keeps ``reclip``).

    Raises:
        ValueError: for an unknown key or a wrong type anywhere in the mapping (the schema's
            ``ConfigError``, naming the key and the value), and for every invalid value, as
            raised by the transforms themselves.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from sparsevis.transforms import sensor_pipeline
        >>> pipe = sensor_pipeline({"noise": {"std": 0.03}, "ablation": {"rays": [8, 9, 10, 11]}})
        >>> [type(t).__name__ for t in pipe]
        ['RayClip', 'RayNoise', 'RayAblation']
        >>> td = TensorDict(rays=torch.full((2, 11), float("inf")), batch_size=[2])
        >>> out = pipe(td)["rays"]
        >>> bool((out[:, 7:] == 0.1).all()), bool(((out[:, :7] >= 0.1) & (out[:, :7] <= 8.0)).all())
        (True, True)
        >>> [type(t).__name__ for t in sensor_pipeline()]
        ['RayClip']
    """
    conf = retyped(TransformsConfig, cfg, "transforms", kw)  # unknown keys, wrong types: ConfigError
    key = tuple(conf.ray_key) if isinstance(conf.ray_key, list) else conf.ray_key  # a nested key as a YAML list
    transforms = [RayClip(low=conf.clip.low, high=conf.clip.high, in_keys=[key])]
    transforms += _noise_and_unit_faults(conf, key, generator)
    transforms += _reading_faults(conf, key, generator)
    ablation = _ablation(conf, key, generator)
    if ablation.ray_index.numel() or ablation._random:
        transforms.append(ablation)
    if conf.history.frames > 0:
        transforms.append(RayHistory(conf.history.frames, conf.history.stride, in_keys=[key], out_keys=[HISTORY_KEY]))
    return Compose(*transforms)


def _noise_and_unit_faults(conf: TransformsConfig, key, generator) -> list:
    """A unit's gain and offset (re-clipped), then the noise: the transforms before the
    reading faults, each only where its ``std`` is above 0."""
    sensor_range = (conf.clip.low, conf.clip.high)
    noise = conf.noise
    out = []
    if conf.scale.std > 0:
        out.append(RayScale(conf.scale.std, clip=sensor_range, generator=generator, in_keys=[key]))
    if conf.bias.std > 0:
        out.append(RayBias(conf.bias.std, clip=sensor_range, generator=generator, in_keys=[key]))
    if not _is_zero_std(noise.std):
        clip = sensor_range if noise.reclip else None
        out.append(RayNoise(noise.std, clip=clip, enabled=noise.enabled, generator=generator, in_keys=[key]))
    return out


def _reading_faults(conf: TransformsConfig, key, generator) -> list:
    """A frozen ray, spurious returns, rays with no echo and late readings, each only where
    its ``p`` or ``steps`` is above 0."""
    spikes, dropout = conf.spikes, conf.dropout
    out = []
    if conf.stuck.p > 0:
        out.append(RayStuck(conf.stuck.p, generator=generator, in_keys=[key]))
    if spikes.p > 0:
        out.append(RaySpikes(spikes.p, spikes.low, spikes.high, generator=generator, in_keys=[key]))
    if dropout.p > 0:
        fill = conf.clip.high if dropout.fill is None else dropout.fill
        out.append(RayDropout(dropout.p, fill=fill, generator=generator, in_keys=[key]))
    if conf.latency.steps > 0:
        out.append(RayLatency(conf.latency.steps, in_keys=[key]))
    return out


def _ablation(conf: TransformsConfig, key, generator) -> RayAblation:
    """The ray ablation of ``conf.ablation`` (its fill ``None``: ``clip.low``)."""
    abl = conf.ablation
    return RayAblation(
        rays=abl.rays if abl.mask is None or abl.rays else None,
        mask=abl.mask,
        fill=conf.clip.low if abl.fill is None else abl.fill,
        p=abl.p,
        resample=abl.resample,
        generator=generator,
        in_keys=[key],
    )
