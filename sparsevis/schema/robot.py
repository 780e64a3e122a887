"""Schema of the ``robot`` group (``conf/robot/anymal_b.yaml``, mounted at ``env.robot``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import List

from omegaconf import MISSING


@dataclass
class RobotConfig:
    source: str = MISSING    # bundled | menagerie (checked by envs/factory.py)
    kp: float = MISSING
    kd: float = MISSING
    torque_limit: float = MISSING
    action_scale: float = MISSING
    action_clip: float = MISSING
    foot_condim: int = MISSING
    nominal_pose: List[float] = MISSING
