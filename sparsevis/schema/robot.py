"""Schema of the ``robot`` group (``conf/robot/anymal_b.yaml``, mounted at ``env.robot``)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import List


from .rules import ruled


#: ``robot.source``: the robot model's origin (``envs/robot.py``).
SOURCES = ("bundled", "menagerie")

#: The bodies of ANYmal B (either source): what the contact lists of ``env.reward`` and
#: ``env.termination`` may name (``sparsevis.envs.robot.BODY_NAMES``).
BODY_NAMES = ("base", *(f"{leg}_{part}" for leg in ("LF", "RF", "LH", "RH") for part in ("HIP", "THIGH", "SHANK")))


@dataclass
class RobotConfig:
    source: str = ruled(choices=SOURCES)
    kp: float = ruled(gt=0)
    kd: float = ruled(gt=0)
    torque_limit: float = ruled(gt=0)  # N m
    action_scale: float = ruled(gt=0)  # rad per unit of action
    action_clip: float = ruled(gt=0)
    foot_condim: int = ruled(choices=(1, 3, 4, 6))
    nominal_pose: List[float] = ruled(length=12)  # rad, the 12 joints (HAA, HFE, KFE x LF, RF, LH, RH)
