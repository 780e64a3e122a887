"""ANYmal B as a dm_control composer Entity with joint-position (PD) control.

Frames and units: the base frame has +x forward, +y left, +z up; joint angles in rad,
torques in N m. The action of the policy is a vector of 12 offsets from the nominal
standing pose, scaled by ``action_scale`` (rad per unit action): ``q_des = q_nominal +
action_scale * clip(a, -action_clip, action_clip)``.

PD control: the desired angles are tracked by MuJoCo ``position`` actuators with
stiffness ``kp`` (N m / rad) and damping ``kd`` (N m s / rad), torques saturated at
``torque_limit``. The policy sets the targets at the control rate (100 Hz, zero-order
hold); MuJoCo evaluates the PD law at every physics step (400 Hz). Holding a PD *torque*
for four 2.5 ms steps, as an explicit 100 Hz loop would, is less stable at the gains a 33 kg
robot needs; the targets still change only at 100 Hz, as in the paper. (With the Euler
integrator the actuator's kd term is explicit; only the joints' own damping of 1 N m s/rad
is integrated implicitly.)

Model sources: ``source="bundled"`` (default) loads the collision model shipped in
``sparsevis/envs/assets`` (MuJoCo Menagerie / ANYbotics, BSD-3, meshes removed);
``source="menagerie"`` loads the full-mesh model through the optional
``mujoco_menagerie`` package, which honours ``MENAGERIE_ROOT``.
"""

from __future__ import annotations

import os
from importlib import resources
from typing import Sequence

import numpy as np
from dm_control import composer, mjcf

from sparsevis.schema.robot import BODY_NAMES  # noqa: F401 - re-exported: the contact lists may name these
from sparsevis.schema.robot import SOURCES as ROBOT_SOURCES
from sparsevis.schema.robot import RobotConfig
from sparsevis.schema.rules import check_rules

LEGS = ("LF", "RF", "LH", "RH")
JOINT_KINDS = ("HAA", "HFE", "KFE")
JOINT_NAMES = tuple(f"{leg}_{kind}" for leg in LEGS for kind in JOINT_KINDS)
FOOT_BODIES = tuple(f"{leg}_SHANK" for leg in LEGS)  # the foot sphere hangs off the shank
SOURCES = ROBOT_SOURCES  # robot.source, a rule of its schema field


def bundled_model_path() -> str:
    """Path of the ANYmal B collision model shipped inside the package."""
    return str(resources.files("sparsevis.envs.assets").joinpath("anymal_b.xml"))


def _load_menagerie_root() -> mjcf.RootElement:
    try:
        import mujoco_menagerie  # type: ignore[import-not-found]
    except ImportError as err:  # pragma: no cover - optional dependency
        raise ImportError(
            "robot.source='menagerie' needs the optional `mujoco_menagerie` package "
            "(pip install sparsevis[menagerie]) and, offline, MENAGERIE_ROOT pointing at a "
            "folder that holds anybotics_anymal_b/; use robot.source='bundled' otherwise"
        ) from err
    root = os.environ.get("MENAGERIE_ROOT")
    if root:
        path = os.path.join(root, "anybotics_anymal_b", "anymal_b.xml")
        if not os.path.exists(path):
            raise FileNotFoundError(f"MENAGERIE_ROOT={root!r} holds no {path!r}")
        return mjcf.from_path(path)
    model = mujoco_menagerie.load("anybotics_anymal_b")  # pragma: no cover
    return mjcf.from_xml_string(model) if isinstance(model, str) else model


class AnymalB(composer.Entity):
    """ANYmal B quadruped (33.3 kg, 12 actuated joints) for joint-position control.

    Args:
        nominal_pose: 12 joint angles (rad) in ``JOINT_NAMES`` order: the standing pose the
            action is an offset from.
        kp: PD stiffness, N m / rad.
        kd: PD damping, N m s / rad.
        torque_limit: actuator torque saturation, N m.
        action_scale: rad per unit of action.
        action_clip: actions are clipped to ``[-action_clip, action_clip]`` before scaling.
        source: ``"bundled"`` or ``"menagerie"`` (see module docstring).
        foot_condim: contact dimensionality of the feet. Menagerie uses 6 (sliding,
            torsional and rolling friction); 3 (sliding friction only) is the point contact
            with Coulomb friction of RaiSim, the paper's simulator, and simulates ~3.5x faster
            here (``python -m sparsevis.bench env`` and docs/performance.md).
    """

    def _build(
        self,
        nominal_pose: Sequence[float],
        kp: float = 50.0,
        kd: float = 0.2,
        torque_limit: float = 40.0,
        action_scale: float = 0.3,
        action_clip: float = 3.0,
        source: str = "bundled",
        foot_condim: int = 3,
        name: str = "anymal_b",
    ):
        # The arguments are the fields of env.robot: its schema's rules, as on the config path.
        args = dict(kp=kp, kd=kd, torque_limit=torque_limit, action_scale=action_scale, action_clip=action_clip)
        check_rules(
            RobotConfig,
            {"source": source, "nominal_pose": list(nominal_pose), **args, "foot_condim": foot_condim},
            "robot",
        )
        root = mjcf.from_path(bundled_model_path()) if source == "bundled" else _load_menagerie_root()
        foot_default = root.find("default", "foot")
        if foot_default is not None:
            foot_default.geom.condim = foot_condim
        root.model = name
        self._mjcf_root = root
        # composer adds the free joint when the arena attaches the robot (add_free_entity).
        base = root.find("body", "base")
        if base.freejoint is not None:
            base.freejoint.remove()
        base.pos = (0.0, 0.0, 0.0)
        base.quat = None
        self._actuators = tuple(root.find("actuator", n) for n in JOINT_NAMES)
        self._joints = tuple(root.find("joint", n) for n in JOINT_NAMES)
        for act in self._actuators:
            act.kp = kp
            act.kv = kd
            act.forcerange = (-torque_limit, torque_limit)
        self._base = base
        self._nominal = np.asarray(nominal_pose, dtype=np.float64)
        self._action_scale = float(action_scale)
        self._action_clip = float(action_clip)

    def _build_observables(self):
        # Observations are assembled by the Task from physics; the robot exposes none.
        return composer.Observables(self)

    @property
    def mjcf_model(self):
        return self._mjcf_root

    @property
    def base(self):
        """The floating base body (mjcf element)."""
        return self._base

    @property
    def joints(self):
        """The 12 actuated hinge joints in ``JOINT_NAMES`` order."""
        return self._joints

    @property
    def actuators(self):
        """The 12 position actuators in ``JOINT_NAMES`` order."""
        return self._actuators

    @property
    def nominal_pose(self) -> np.ndarray:
        return self._nominal.copy()

    def joint_targets(self, action: np.ndarray) -> np.ndarray:
        """Desired joint angles (rad) for policy actions ``(..., 12)`` (pure map, no physics)."""
        a = np.asarray(action, dtype=np.float64)
        return self._nominal + self._action_scale * np.minimum(np.maximum(a, -self._action_clip), self._action_clip)
