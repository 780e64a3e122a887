"""Non-learned controllers that exercise the harness without a trained policy.

``policy=scripted`` in ``sparsevis.evaluate`` uses one of these (``scripted.gait``):

* ``stand``: action 0, i.e. the nominal standing pose held by the PD controller. On flat
  ground it never falls (success 100 %); on a course it never reaches the goal (0 %).
* ``trot``: an open-loop diagonal trot around the nominal pose: legs LF+RH and RF+LH in
  anti-phase at ``frequency`` Hz, hip flexion (HFE) swinging ``± hip_amplitude`` rad (forward
  while the leg is lifted) and the knee (KFE) flexing by up to ``knee_amplitude`` rad in
  swing. With the defaults it shuffles forward at ~0.25 m/s on flat ground; it ignores the
  command and the rays: a moving robot for plots and videos, not a walker.

Actions are in the env's action units: joint offsets from the nominal pose divided by
``robot.action_scale`` (rad per unit; see ``sparsevis.envs.robot``).
"""

from __future__ import annotations

import math
from typing import Mapping

import torch
from omegaconf import OmegaConf
from tensordict import TensorDictBase

from sparsevis.schema import EnvConfig, RobotConfig, check_rules, retyped, structured
from sparsevis.schema.policy import GAITS, ScriptedPolicyConfig

__all__ = ["ScriptedPolicy", "GAITS"]

# Joint order of sparsevis.envs.robot.JOINT_NAMES: (HAA, HFE, KFE) x (LF, RF, LH, RH).
_PHASE = (0.0, math.pi, math.pi, 0.0)  # LF, RF, LH, RH: diagonal pairs in anti-phase
_KNEE_SIGN = (-1.0, -1.0, 1.0, 1.0)  # flexion direction of KFE (fore -, hind +)


class ScriptedPolicy:
    """A scripted controller with the ``act(td)`` interface of ``LoadedPolicy``."""

    def __init__(
        self,
        gait: str = "stand",
        *,
        control_dt: float = 0.01,
        action_scale: float = 0.3,
        frequency: float = 2.5,
        hip_amplitude: float = 0.1,
        knee_amplitude: float = 0.3,
        n_actions: int = 12,
    ):
        # gait one of GAITS, action_scale and control_dt > 0: the schemas' own rules, for direct
        # callers as for plan.resolve_policy's config
        check_rules(ScriptedPolicyConfig, {"gait": gait}, "ScriptedPolicy")
        check_rules(EnvConfig, {"control_dt": control_dt}, "ScriptedPolicy")
        check_rules(RobotConfig, {"action_scale": action_scale}, "ScriptedPolicy")
        self.gait = gait
        self.control_dt = float(control_dt)
        self.action_scale = float(action_scale)
        self.frequency = float(frequency)
        self.hip_amplitude = float(hip_amplitude)
        self.knee_amplitude = float(knee_amplitude)
        self.n_actions = int(n_actions)
        self.env_cfg = None
        self.transforms_cfg = None
        self.meta = {"policy": f"scripted-{gait}"}
        self._step = 0

    @classmethod
    def from_config(cls, cfg: Mapping | ScriptedPolicyConfig, env_cfg: Mapping | EnvConfig) -> "ScriptedPolicy":
        """From ``conf/evaluate.yaml``'s ``policy=scripted`` and the env config.

        Args:
            cfg: the policy (``gait``, ``frequency``, hip and knee amplitudes): a
                ``ScriptedPolicyConfig``, or a mapping checked against it here.
            env_cfg: the env config (``control_dt``, ``robot.action_scale``): an ``EnvConfig``,
                or a mapping typed here (``_env_config``).
        """
        policy, env = retyped(ScriptedPolicyConfig, cfg, "policy"), _env_config(env_cfg)
        return cls(
            policy.gait,
            control_dt=float(env.control_dt),
            action_scale=float(env.robot.action_scale),
            frequency=float(policy.frequency),
            hip_amplitude=float(policy.hip_amplitude),
            knee_amplitude=float(policy.knee_amplitude),
        )

    @property
    def name(self) -> str:
        return f"scripted-{self.gait}"

    def reset(self) -> None:
        """Restart the gait clock (a new batch of episodes)."""
        self._step = 0

    def offsets(self, t: float) -> torch.Tensor:
        """Joint offsets (rad) from the nominal pose at time ``t`` (s)."""
        q = torch.zeros(self.n_actions)
        if self.gait == "trot":
            w = 2 * math.pi * self.frequency * t
            for leg, (phase, knee) in enumerate(zip(_PHASE, _KNEE_SIGN)):
                s = math.sin(w + phase)
                q[3 * leg + 1] = -self.hip_amplitude * s  # swing forward while the knee lifts
                q[3 * leg + 2] = knee * self.knee_amplitude * max(s, 0.0)
        return q

    def act(self, td: TensorDictBase) -> TensorDictBase:
        t = self._step * self.control_dt
        self._step += 1
        action = (self.offsets(t) / self.action_scale).expand(*td.batch_size, self.n_actions)
        td.set("action", action.clone())
        return td

    __call__ = act


def _env_config(env_cfg: Mapping | EnvConfig) -> EnvConfig:
    """``env_cfg`` as an ``EnvConfig``: an instance as it is; a mapping merged over the schema
    (unknown, missing and mistyped keys refused), its rules and relations left to the checks
    of the env it runs (an evaluation's base env is only held to them in each scenario's, and
    ``ScriptedPolicy`` holds the values it reads to their rules)."""
    if isinstance(env_cfg, EnvConfig):
        return env_cfg
    return OmegaConf.to_object(structured(EnvConfig, env_cfg, "env"))
