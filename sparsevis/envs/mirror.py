"""The robot's left-right mirror (reflection y -> -y about its sagittal plane) as data.

ANYmal B is symmetric about its sagittal plane and the ray fan lies in it, so the mirror of a
state sees the same rays. Each observation and the action is mirrored by one
:class:`MirrorMap`: entry ``i`` of the mirror is ``sign[i] * x[source[i]]``. The joints swap
legs (LF <-> RF, LH <-> RH) and the abduction joints (HAA, all about the base's x axis) flip
sign; the proprioceptive entries that flip are the lateral components of vectors (the world
z axis in the base frame, the velocity error, the base velocity) and the x and z components
of the angular velocity (an axial vector), and the yaw error. ``OBSERVATION_MIRRORS`` names
the map of each observation key (``tests/envs/test_mirror.py`` pins that it covers every
entry and that one MuJoCo step commutes with it).
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from sparsevis.envs.privileged import N_FEET, SCAN_X
from sparsevis.envs.robot import JOINT_NAMES, LEGS

#: Leg -> its mirror image.
MIRROR_LEG = {"LF": "RF", "RF": "LF", "LH": "RH", "RH": "LH"}
#: Joints whose angle flips sign in the mirror (rotation about the base x axis).
FLIPPED_JOINT_KINDS = ("HAA",)


@dataclass(frozen=True)
class MirrorMap:
    """``mirror(x)[..., i] = sign[i] * x[..., source[i]]`` over the last dimension.

    Args:
        source: for each entry, the entry it is taken from (a permutation).
        sign: +1 or -1 for each entry.
    """

    source: tuple[int, ...]
    sign: tuple[float, ...]

    def __post_init__(self) -> None:
        n = len(self.source)
        if sorted(self.source) != list(range(n)):
            raise ValueError(f"MirrorMap source={self.source} must be a permutation of 0..{n - 1}")
        if len(self.sign) != n or any(s not in (1.0, -1.0) for s in self.sign):
            raise ValueError(f"MirrorMap sign={self.sign} must hold {n} entries, each +1 or -1")

    @property
    def dim(self) -> int:
        return len(self.source)

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        if x.shape[-1] != self.dim:
            raise ValueError(f"a mirror of {self.dim} entries got a last dimension of {x.shape[-1]}")
        index = torch.as_tensor(self.source, device=x.device)
        sign = torch.as_tensor(self.sign, dtype=x.dtype, device=x.device)
        return x.index_select(-1, index) * sign

    def __add__(self, other: "MirrorMap") -> "MirrorMap":
        """The map of ``cat([a, b], -1)`` from the maps of ``a`` and ``b``."""
        return MirrorMap(self.source + tuple(i + self.dim for i in other.source), self.sign + other.sign)


def identity(n: int) -> MirrorMap:
    return MirrorMap(tuple(range(n)), (1.0,) * n)


def flipped(n: int, flips: set[int]) -> MirrorMap:
    """``n`` entries in place, those of ``flips`` negated."""
    return MirrorMap(tuple(range(n)), tuple(-1.0 if i in flips else 1.0 for i in range(n)))


def legs_swapped(per_leg: int, flips: set[int] = frozenset()) -> MirrorMap:
    """``per_leg`` entries for each leg of ``LEGS`` in turn, each leg's taken from its mirror
    leg, entry ``k`` of a leg negated where ``k`` is in ``flips``."""
    source, sign = [], []
    for leg in LEGS:
        start = LEGS.index(MIRROR_LEG[leg]) * per_leg
        source += [start + k for k in range(per_leg)]
        sign += [-1.0 if k in flips else 1.0 for k in range(per_leg)]
    return MirrorMap(tuple(source), tuple(sign))


_PER_LEG = len(JOINT_NAMES) // len(LEGS)
_FLIPPED_KINDS = {k for k, name in enumerate(JOINT_NAMES[:_PER_LEG]) if name.split("_")[1] in FLIPPED_JOINT_KINDS}

#: The 12 joint angles, velocities or actions in ``JOINT_NAMES`` order.
JOINTS = legs_swapped(_PER_LEG, _FLIPPED_KINDS)


def proprio_mirror(joints: MirrorMap) -> MirrorMap:
    """The map of ``proprio`` (``envs/task.py``'s 37 entries) with ``joints`` for the joint
    angles and velocities: base height; world z in the base frame (y flips); yaw error
    (flips); velocity error x, y (y flips); joint angles; base velocity (y flips); base
    angular velocity (x and z flip); joint velocities."""
    return (
        identity(1)
        + flipped(3, {1})
        + flipped(1, {0})
        + flipped(2, {1})
        + joints
        + flipped(3, {1})
        + flipped(3, {0, 2})
        + joints
    )


PROPRIO = proprio_mirror(JOINTS)

#: The action: 12 joint-target offsets from the (symmetric) nominal pose.
ACTION = JOINTS

#: ``privileged`` (``envs/privileged.py``): heights along the heading (in the sagittal plane),
#: the four feet's clearances (legs swap), the obstacle height.
PRIVILEGED = identity(len(SCAN_X)) + legs_swapped(N_FEET // len(LEGS)) + identity(1)


def observation_mirrors(n_rays: int) -> dict[str, MirrorMap]:
    """The map of each observation key the env emits; the rays (a fan in the sagittal plane)
    are their own mirror."""
    return {"proprio": PROPRIO, "rays": identity(n_rays), "privileged": PRIVILEGED}
