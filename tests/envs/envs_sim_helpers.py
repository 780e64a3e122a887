"""Helpers of the simulation acceptance tests (tests/envs): put a sub-environment's robot
into a known state through plain MuJoCo, not through the Task under test."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import torch
from tensordict import TensorDict

from sparsevis.envs.robot import JOINT_NAMES


def quat_about(axis: str, angle: float) -> np.ndarray:
    """MuJoCo quaternion (w, x, y, z) of a right-handed rotation by ``angle`` about a world axis."""
    v = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}[axis]
    s = math.sin(angle / 2)
    return np.array([math.cos(angle / 2), v[0] * s, v[1] * s, v[2] * s])


def quat_mul(a, b) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mulQuat(out, np.asarray(a, float), np.asarray(b, float))
    return out


def free_joint(physics) -> tuple[int, int]:
    """(qpos address, dof address) of the model's only free joint, the robot's base."""
    m = physics.model.ptr
    free = np.flatnonzero(m.jnt_type == mujoco.mjtJoint.mjJNT_FREE)
    assert len(free) == 1, "the robot must be the model's only free body"
    return int(m.jnt_qposadr[free[0]]), int(m.jnt_dofadr[free[0]])


def joint_addresses(physics) -> tuple[np.ndarray, np.ndarray]:
    """qpos and dof addresses of the 12 actuated joints in ``JOINT_NAMES`` order."""
    m = physics.model.ptr
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, f"anymal_b/{n}") for n in JOINT_NAMES]
    assert min(ids) >= 0
    return np.asarray(m.jnt_qposadr[ids]), np.asarray(m.jnt_dofadr[ids])


def set_state(
    physics,
    pos,
    quat=(1.0, 0.0, 0.0, 0.0),
    lin_vel=(0.0, 0.0, 0.0),
    ang_vel=(0.0, 0.0, 0.0),
    joints=None,
    joint_vel=None,
    new_time: bool = True,
) -> None:
    """Writes a base pose/velocity (free-joint qvel: world linear, body-frame angular velocity)
    and joint angles/velocities, then ``mj_forward``.

    ``new_time`` advances ``data.time`` by 1 us: the Task caches its measurements per
    (time, episode) key (see ``test_task.test_observe_reports_an_externally_set_state``), so
    an external state change must look like a new instant to be measured again.
    """
    d = physics.data.ptr
    q0, v0 = free_joint(physics)
    quat = np.asarray(quat, float)
    d.qpos[q0 : q0 + 3] = pos
    d.qpos[q0 + 3 : q0 + 7] = quat / np.linalg.norm(quat)
    d.qvel[v0 : v0 + 3] = lin_vel
    d.qvel[v0 + 3 : v0 + 6] = ang_vel
    jq, jv = joint_addresses(physics)
    if joints is not None:
        d.qpos[jq] = joints
    d.qvel[jv] = 0.0 if joint_vel is None else joint_vel
    if new_time:
        d.time += 1e-6
    mujoco.mj_forward(physics.model.ptr, d)


def actions(n_envs: int, values) -> TensorDict:
    """An action TensorDict (batch [n_envs]) of the given (n_envs, 12) or (12,) values."""
    a = torch.as_tensor(np.broadcast_to(np.asarray(values, np.float32), (n_envs, 12)).copy())
    return TensorDict(action=a, batch_size=[n_envs])
