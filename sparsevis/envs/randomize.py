"""Domain randomisation (``env.randomize``; not the paper's, off by default): per episode a
friction scale, a payload, a motor strength per joint and a pitch of the ray fan's mount,
drawn from the episode's generator, and pushes at a fixed interval.

The draws are pure functions; ``ModelRandomizer`` holds one MuJoCo model's nominal values
and writes an episode's draw into it. With the defaults nothing is drawn and nothing is
written, so the paper's rollouts are unchanged bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from sparsevis.schema.env import RandomizeConfig, randomizes

__all__ = ["EpisodeDynamics", "ModelRandomizer", "draw_dynamics", "draw_push", "mount_rotation", "push_steps"]


@dataclass(frozen=True)
class EpisodeDynamics:
    """One episode's draw: the friction scale, the payload (kg), the motor strength of each
    joint (the actuators' order) and the mount's pitch (rad, > 0: the fan tilts down)."""

    friction_scale: float
    payload_kg: float
    motor_strength: np.ndarray
    ray_pitch: float


def draw_dynamics(cfg: RandomizeConfig, n_joints: int, rng: np.random.Generator) -> EpisodeDynamics | None:
    """An episode's dynamics, uniform in each of ``cfg``'s ranges; ``None`` (and nothing
    drawn from ``rng``) where ``cfg`` randomises nothing."""
    if not randomizes(cfg):
        return None
    return EpisodeDynamics(
        friction_scale=float(rng.uniform(*cfg.friction_scale)),
        payload_kg=float(rng.uniform(*cfg.payload_kg)),
        motor_strength=rng.uniform(*cfg.motor_strength, size=n_joints),
        ray_pitch=math.radians(float(rng.uniform(*cfg.ray_pitch_deg))),
    )


def mount_rotation(pitch: float) -> np.ndarray:
    """The rotation (3x3) of the ray fan's mount about the base's y axis by ``pitch`` (rad):
    a positive pitch turns the base's +x towards -z, the fan further down."""
    c, s = math.cos(pitch), math.sin(pitch)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def push_steps(cfg: RandomizeConfig, control_dt: float) -> int:
    """Control steps between pushes (0: no pushes)."""
    return int(round(cfg.push_interval_s / control_dt)) if cfg.push_interval_s > 0 else 0


def draw_push(cfg: RandomizeConfig, rng: np.random.Generator) -> np.ndarray:
    """A push: the base's new planar velocity (m/s, world x and y), uniform in
    ``[-push_velocity, push_velocity]^2`` (legged_gym's ``_push_robots``)."""
    return rng.uniform(-cfg.push_velocity, cfg.push_velocity, size=2)


class ModelRandomizer:
    """Writes an episode's dynamics into a MuJoCo model, from its nominal values.

    Args:
        model: the model (its arrays are written in place).
        friction_geoms: the geoms whose sliding friction is scaled (the feet, which impose
            theirs as ``priority`` 1, and the terrain).
        base_body: the body that carries the payload.
        actuators: the joints' position actuators, whose gains and force limits the motor
            strength scales.
    """

    def __init__(self, model: mujoco.MjModel, friction_geoms, base_body: int, actuators):
        self._model = model
        self._geoms = np.asarray(friction_geoms, dtype=int)
        self._base = int(base_body)
        self._act = np.asarray(actuators, dtype=int)
        self._friction = model.geom_friction[self._geoms, 0].copy()
        self._mass = float(model.body_mass[self._base])
        self._gain = model.actuator_gainprm[self._act, 0].copy()
        self._bias = model.actuator_biasprm[self._act, 1:3].copy()
        self._force = model.actuator_forcerange[self._act].copy()

    def apply(self, dynamics: EpisodeDynamics | None) -> None:
        """Write ``dynamics`` into the model (``None``: the nominal values)."""
        m = self._model
        friction, payload, strength = 1.0, 0.0, np.ones(len(self._act))
        if dynamics is not None:
            friction, payload, strength = dynamics.friction_scale, dynamics.payload_kg, dynamics.motor_strength
        m.geom_friction[self._geoms, 0] = self._friction * friction
        m.body_mass[self._base] = self._mass + payload
        # A position actuator's torque is gain * q_des + bias1 * q + bias2 * qdot, clipped to
        # its force range: scaling all of them scales the torque the joint can give.
        m.actuator_gainprm[self._act, 0] = self._gain * strength
        m.actuator_biasprm[self._act, 1:3] = self._bias * strength[:, None]
        m.actuator_forcerange[self._act] = self._force * strength[:, None]
