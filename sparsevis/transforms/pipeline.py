"""sensor_pipeline: the paper's sensor chain (clip -> noise -> re-clip -> ablate) from a config."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from torchrl.envs.transforms import Compose

from sparsevis.schema import TransformsConfig, checked
from sparsevis.transforms.ablation import RayAblation
from sparsevis.transforms.clip import RayClip
from sparsevis.transforms.episode_faults import RayBias, RayLatency, RayScale, RayStuck
from sparsevis.transforms.faults import RayDropout, RaySpikes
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


def sensor_pipeline(cfg: Mapping[str, Any] | None = None, *, generator: Any = None, **kw: Any) -> Compose:
    """Builds the paper's sensor model as a :class:`~torchrl.envs.transforms.Compose`.

    The chain is, in this order:

    1. :class:`RayClip` to ``clip.low``-``clip.high``: the measurement of a real sensor
       lies in its range, and no-hit rays (``inf``/``NaN``) become ``clip.high``, so noise
       is added to finite numbers (noise on ``inf`` would stay ``inf``).
    2. :class:`RayNoise` with ``noise.std`` (only if some ``std`` is non-zero), re-clipped
       to the same range if ``noise.reclip`` (a real sensor cannot report a distance
       outside its range, however noisy), which keeps the spec ``Bounded``.
    3. The sensor faults (not the paper's; each only where its ``std``, ``p`` or ``steps`` is
       above 0): a unit's gain and offset (:class:`RayScale`, :class:`RayBias`, re-clipped,
       before the noise), then after it a frozen ray (:class:`RayStuck`), spurious returns
       (:class:`RaySpikes`), rays with no echo (:class:`RayDropout`, reading ``dropout.fill``;
       ``null``: ``clip.high``) and late readings (:class:`RayLatency`).
    4. :class:`RayAblation` (only if ``ablation.rays``/``ablation.mask`` selects rays or
       ``ablation.p > 0``), last, so that an ablated ray is *exactly* the fill value,
       "forcefully set to the minimum allowed threshold" as in the paper, rather than a
       noisy version of it. ``ablation.fill: null`` means ``clip.low``.

    Args:
        cfg (mapping or DictConfig, optional): the configuration, merged section by
            section over :data:`DEFAULT_SENSOR_CONFIG`::

                ray_key: rays            # key of the ray distances (in_keys = out_keys)
                clip: {low: 0.1, high: 8.0}
                noise: {std: 0.0, reclip: true, enabled: true}   # std: float or one per ray
                ablation: {rays: [], mask: null, fill: null, p: 0.0, resample: episode}
                scale: {std: 0.0}
                bias: {std: 0.0}
                stuck: {p: 0.0}
                spikes: {p: 0.0, low: 0.1, high: 8.0}
                dropout: {p: 0.0, fill: null}
                latency: {steps: 0}

        generator (torch.Generator or a sequence of them, optional): the private RNG of the
            noise and the random ablation (a sequence: one per batch row, so that every row,
            e.g. an evaluation episode, draws from its own stream); ``None``: torch's global RNG.
        **kw: the same top-level keys, merged over ``cfg`` (a section given here is
            merged key by key, e.g. ``noise={"std": 0.03}`` keeps ``reclip``).

    Returns:
        Compose: ``Compose(RayClip, [RayScale], [RayBias], [RayNoise], [RayStuck], [RaySpikes],
        [RayDropout], [RayLatency], [RayAblation])``.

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
    conf = checked(TransformsConfig, cfg, "transforms", kw)  # unknown keys, wrong types: ConfigError

    key = conf["ray_key"]
    if isinstance(key, list):
        key = tuple(key)  # a nested key written as a YAML list
    clip_cfg, noise_cfg, abl_cfg = conf["clip"], conf["noise"], conf["ablation"]

    clip = RayClip(low=clip_cfg["low"], high=clip_cfg["high"], in_keys=[key])
    transforms = [clip]
    sensor_range = (clip_cfg["low"], clip_cfg["high"])
    if conf["scale"]["std"] > 0:
        transforms.append(RayScale(conf["scale"]["std"], clip=sensor_range, generator=generator, in_keys=[key]))
    if conf["bias"]["std"] > 0:
        transforms.append(RayBias(conf["bias"]["std"], clip=sensor_range, generator=generator, in_keys=[key]))
    if not _is_zero_std(noise_cfg["std"]):
        transforms.append(
            RayNoise(
                noise_cfg["std"],
                clip=(clip_cfg["low"], clip_cfg["high"]) if noise_cfg["reclip"] else None,
                enabled=noise_cfg["enabled"],
                generator=generator,
                in_keys=[key],
            )
        )

    spikes, dropout = conf["spikes"], conf["dropout"]
    if conf["stuck"]["p"] > 0:
        transforms.append(RayStuck(conf["stuck"]["p"], generator=generator, in_keys=[key]))
    if spikes["p"] > 0:
        transforms.append(RaySpikes(spikes["p"], spikes["low"], spikes["high"], generator=generator, in_keys=[key]))
    if dropout["p"] > 0:
        fill = clip_cfg["high"] if dropout["fill"] is None else dropout["fill"]
        transforms.append(RayDropout(dropout["p"], fill=fill, generator=generator, in_keys=[key]))
    if conf["latency"]["steps"] > 0:
        transforms.append(RayLatency(conf["latency"]["steps"], in_keys=[key]))

    fill = abl_cfg["fill"]
    ablation = RayAblation(
        rays=abl_cfg["rays"] if abl_cfg["mask"] is None or abl_cfg["rays"] else None,
        mask=abl_cfg["mask"],
        fill=clip_cfg["low"] if fill is None else fill,
        p=abl_cfg["p"],
        resample=abl_cfg["resample"],
        generator=generator,
        in_keys=[key],
    )
    if ablation.ray_index.numel() or ablation._random:
        transforms.append(ablation)
    return Compose(*transforms)
