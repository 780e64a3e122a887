"""Ray transforms: the paper's depth-sensor model as reusable TorchRL transforms.

* :class:`RayClip` - sensor range (0.1-8 m), no-hit (``inf``/``NaN``) -> max range.
* :class:`RayNoise` - additive Gaussian noise, optional re-clip (Table IV).
* :class:`RayAblation` - rays forced to a fill value, fixed or random (Sec. III-C).
* :class:`RayDropout`, :class:`RaySpikes` - per-step sensor faults: no echo, spurious returns.
* :class:`RayBias`, :class:`RayScale`, :class:`RayStuck`, :class:`RayLatency` - per-episode faults:
  a unit's offset or gain, a frozen ray, late readings.
* :class:`RayHistory` - earlier readings as an observation of their own (``ray_history``).
* :func:`sensor_pipeline` - these composed in the paper's order from a config.

See ``docs/transforms.md``.
"""

from sparsevis.transforms.ablation import RayAblation
from sparsevis.transforms.clip import RayClip
from sparsevis.transforms.episode_faults import RayBias, RayLatency, RayScale, RayStuck
from sparsevis.transforms.faults import RayDropout, RaySpikes
from sparsevis.transforms.history import RayHistory
from sparsevis.transforms.noise import RayNoise, set_ray_noise
from sparsevis.transforms.pipeline import DEFAULT_SENSOR_CONFIG, sensor_pipeline

__all__ = [
    "DEFAULT_SENSOR_CONFIG",
    "RayAblation",
    "RayBias",
    "RayClip",
    "RayDropout",
    "RayHistory",
    "RayLatency",
    "RayNoise",
    "RayScale",
    "RaySpikes",
    "RayStuck",
    "sensor_pipeline",
    "set_ray_noise",
]
