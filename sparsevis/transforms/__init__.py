"""Ray transforms: the paper's depth-sensor model as reusable TorchRL transforms.

* :class:`RayClip` - sensor range (0.1-8 m), no-hit (``inf``/``NaN``) -> max range.
* :class:`RayNoise` - additive Gaussian noise, optional re-clip (Table IV).
* :class:`RayAblation` - rays forced to a fill value, fixed or random (Sec. III-C).
* :func:`sensor_pipeline` - the three composed in the paper's order from a config.

See ``docs/transforms.md``.
"""

from sparsevis.transforms.ablation import RayAblation
from sparsevis.transforms.clip import RayClip
from sparsevis.transforms.noise import RayNoise, set_ray_noise
from sparsevis.transforms.pipeline import DEFAULT_SENSOR_CONFIG, sensor_pipeline

__all__ = [
    "DEFAULT_SENSOR_CONFIG",
    "RayAblation",
    "RayClip",
    "RayNoise",
    "sensor_pipeline",
    "set_ray_noise",
]
