"""Schema of the ``sensor`` group (``conf/sensor/fan11.yaml``, mounted at ``env.sensor``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import List


from .rules import ruled


@dataclass
class SensorConfig:
    n_rays: int = ruled(ge=2, integer=True)
    fov_deg: float = ruled(gt=0, lt=90, unit="degrees")
    position: List[float] = ruled(length=3)  # m, in the base frame
    max_distance: float = ruled(gt=0)  # m
