"""Schema of the ``sensor`` group (``conf/sensor/fan11.yaml``, mounted at ``env.sensor``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import List

from omegaconf import MISSING


@dataclass
class SensorConfig:
    n_rays: int = MISSING
    fov_deg: float = MISSING
    position: List[float] = MISSING
    max_distance: float = MISSING
