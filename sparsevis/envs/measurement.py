"""The batch measurement: every quantity of a control step, for many tasks at once.

Each ``LocomotionTask`` offers its raw state now (``reading()``: views into its MjData, its
episode's command, its contact queries, its swing clock) and the layout that every task of
one config shares (``layout``); ``measure_tasks`` turns them into one ``Measurement``,
vectorised over the tasks. Whoever measures hands each task its row
(``LocomotionTask.record_step``): the batched env measures all its robots once per step, a
lone Task measures itself as a batch of one. Nothing is cached: measuring one state twice
gives the same numbers, as the swing clock is only read here (``record_step`` advances it).

Quantities (``Measurement.quantities``, one row per task; SI units, world frame unless
named otherwise): ``base_pos`` (3), ``rot`` (3 x 3, base to world), ``roll``, ``pitch``,
``yaw``, ``yaw_error`` (psi_ref - psi wrapped to [-pi, pi)), ``v_ref`` and ``v_heading``
(2, heading frame), ``v_body`` and ``w_body`` (3, base frame), ``q``, ``qvel`` and
``torque`` (12, ``robot.JOINT_NAMES`` order), ``collision_count``, ``stumbled``, per foot ``foot_clearance``,
``foot_speed``, ``foot_contact``, ``first_contact``, ``swing`` and ``air_time_next`` (``rewards.feet_air_time_step``),
``terms`` (``rewards.REWARD_TERMS`` order) and ``fallen``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import NamedTuple, Protocol, Sequence

import numpy as np

from sparsevis.envs import rewards


def euler_from_matrix(rot: np.ndarray):
    """(roll, pitch, yaw) in rad, Z-Y-X convention, of body-to-world rotation matrices
    ``(..., 3, 3)``."""
    pitch = -np.arcsin(np.clip(rot[..., 2, 0], -1.0, 1.0))
    roll = np.arctan2(rot[..., 2, 1], rot[..., 2, 2])
    yaw = np.arctan2(rot[..., 1, 0], rot[..., 0, 0])
    return roll, pitch, yaw


def heading_frame(v_world: np.ndarray, yaw) -> np.ndarray:
    """The planar part (x, y) of world vectors ``(..., >=2)`` in the yaw-only (heading) frame."""
    c, s = np.cos(yaw), np.sin(yaw)
    vx, vy = v_world[..., 0], v_world[..., 1]
    return np.stack([c * vx + s * vy, -s * vx + c * vy], axis=-1)


@dataclass(frozen=True, eq=False)
class MeasureLayout:
    """What the tasks of one config share: where the robot's state lies in ``qpos``, ``qvel``
    and the actuators, the reward coefficients and the fall thresholds."""

    qpos_adr: int  # the free joint's first qpos (base position, then quaternion)
    qvel_adr: int  # its first dof (world linear, then body angular velocity)
    joint_qpos: np.ndarray
    joint_qvel: np.ndarray
    act_ids: np.ndarray
    control_dt: float
    coeffs: Mapping[str, float]  # env.reward without fall_penalty and collision_bodies
    cos_max_tilt: float
    min_base_height: float


class Reading(NamedTuple):
    """One task's raw inputs to a batch measurement (``LocomotionTask.reading``)."""

    qpos: np.ndarray  # views into the task's MjData
    qvel: np.ndarray
    base_rot: np.ndarray  # (9,) the base's xmat
    actuator_force: np.ndarray
    v_ref: np.ndarray  # (2,) the episode's command, heading frame
    yaw_ref: float  # psi_ref; NaN: yaw_lead ahead of the measured yaw
    yaw_lead: float
    collision_count: int
    foot_contact: np.ndarray
    air_time: np.ndarray  # the swing clock before this step
    last_foot_contact: np.ndarray
    fall_contact: bool
    max_top: float  # the terrain's highest point (m)
    ground_z: float  # mean terrain height under the hips (m); 0 unless base_height is charged
    hip_heights: np.ndarray  # (4,) each hip above the ground under it (m); 0 unless hip_height is charged
    stumbled: bool  # a foot against a riser face (contacts.foot_stumbles); False unless feet_stumble is charged
    foot_clearance: np.ndarray  # (4,) each foot above the terrain under it (m); 0 unless feet_clearance is charged
    foot_speed: np.ndarray  # (4,) each foot's horizontal speed (m/s); 0 unless feet_clearance is charged


class StateRow(Mapping):
    """One task's row of a batch measurement, read lazily: ``row[k]`` is ``batch[k][i]``.

    The batched env measures every robot at every step and reads few rows one by one, so a
    row is a view into the batch rather than a dict copied per robot."""

    __slots__ = ("_batch", "_i")

    def __init__(self, batch: Mapping[str, np.ndarray], i: int):
        self._batch, self._i = batch, i

    def __getitem__(self, key):
        return self._batch[key][self._i]

    def __iter__(self):
        return iter(self._batch)

    def __len__(self):
        return len(self._batch)


@dataclass(frozen=True, eq=False)
class Measurement:
    """The quantities of n tasks at one instant (module docstring) and their proprioceptive
    vectors ``(n, 37)`` float32 (the layout of ``task.py``)."""

    quantities: dict[str, np.ndarray]
    proprio: np.ndarray

    def __len__(self) -> int:
        return len(self.proprio)

    def row(self, i: int) -> StateRow:
        return StateRow(self.quantities, i)

    def rows(self) -> list[StateRow]:
        return [StateRow(self.quantities, i) for i in range(len(self))]


class MeasuredTask(Protocol):
    """What ``measure_tasks`` reads of a task (``task.LocomotionTask`` offers it)."""

    layout: MeasureLayout

    def reading(self) -> Reading: ...

    def is_below_min_height(self, pos: np.ndarray) -> bool: ...


def measure_tasks(tasks: Sequence[MeasuredTask]) -> Measurement:
    """Measure the current state of every task at once, vectorised over the tasks (which
    share one model layout: they are built from one config). Reads only what each task
    offers (``reading``, ``layout``, ``is_below_min_height``) and changes nothing."""
    layout = tasks[0].layout
    readings = [t.reading() for t in tasks]
    q0, v0 = layout.qpos_adr, layout.qvel_adr
    qpos = np.stack([r.qpos for r in readings])
    qvel = np.stack([r.qvel for r in readings])
    rot = np.stack([r.base_rot for r in readings]).reshape(-1, 3, 3)
    torque = np.stack([r.actuator_force for r in readings])[:, layout.act_ids]
    pos = qpos[:, q0 : q0 + 3]  # the free joint's body is the base: qpos is exact
    v_world, w_body = qvel[:, v0 : v0 + 3], qvel[:, v0 + 3 : v0 + 6]
    roll, pitch, yaw = euler_from_matrix(rot)
    v_ref = np.array([r.v_ref for r in readings])
    # psi_ref: fixed for the episode, or yaw_lead ahead of the measured yaw (NaN marks it).
    yaw_ref = np.array([r.yaw_ref for r in readings])
    lead = np.isnan(yaw_ref)
    if lead.any():
        yaw_ref = np.where(lead, yaw + np.array([r.yaw_lead for r in readings]), yaw_ref)
    batch = {
        "base_pos": pos,
        "rot": rot,
        "roll": roll,
        "pitch": pitch,
        "yaw": yaw,
        "yaw_error": rewards.wrap_angle(yaw_ref - yaw),
        "v_ref": v_ref,
        "v_heading": heading_frame(v_world, yaw),
        "v_body": np.einsum("nji,nj->ni", rot, v_world),
        "w_body": w_body,
        "q": qpos[:, layout.joint_qpos],
        "qvel": qvel[:, layout.joint_qvel],
        "torque": torque,
        "collision_count": np.array([r.collision_count for r in readings], dtype=np.float64),
        "base_height": pos[:, 2] - np.array([r.ground_z for r in readings]),
        "hip_height": np.stack([r.hip_heights for r in readings]),
        "stumbled": np.array([r.stumbled for r in readings], dtype=np.float64),
        "foot_clearance": np.stack([r.foot_clearance for r in readings]),
        "foot_speed": np.stack([r.foot_speed for r in readings]),
    }
    # The swing clock as it would be after this step; record_step keeps it.
    contact = np.stack([r.foot_contact for r in readings])
    batch["foot_contact"] = contact
    batch["first_contact"], batch["swing"], batch["air_time_next"] = rewards.feet_air_time_step(
        np.stack([r.air_time for r in readings]),
        np.stack([r.last_foot_contact for r in readings]),
        contact,
        layout.control_dt,
    )
    terms = np.stack([fn(batch, layout.coeffs) for fn in rewards.REWARD_TERMS.values()], axis=-1)
    proprio = np.concatenate(
        [
            pos[:, 2:3],
            rot[:, 2],
            batch["yaw_error"][:, None],
            v_ref - batch["v_heading"],
            batch["q"],
            batch["v_body"],
            w_body,
            batch["qvel"],
        ],
        axis=1,
    ).astype(np.float32)
    # A fall: tilt, a fatal contact, or the base too low. The height test needs the terrain
    # only for a base below the highest box top plus the minimum height.
    fallen = rot[:, 2, 2] < layout.cos_max_tilt
    fallen |= np.array([r.fall_contact for r in readings])
    low = pos[:, 2] < layout.min_base_height + np.array([r.max_top for r in readings])
    for i in np.flatnonzero(low & ~fallen):
        fallen[i] = tasks[i].is_below_min_height(pos[i])
    batch["fallen"], batch["terms"] = fallen, terms
    return Measurement(batch, proprio)
