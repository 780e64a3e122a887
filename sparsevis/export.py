"""Deploy a policy outside sparsevis: one ONNX or TorchScript graph, ``obs -> action``.

    python -m sparsevis.export anymal_b_delta --format onnx --out anymal_b_delta.onnx
    python -m sparsevis.export runs/X/checkpoints/last.pt --format torchscript --out policy.pt

The graph is self-contained: the rays are clamped to the sensor range the policy was trained
with, the observation normaliser's statistics are constants of the graph, and the output is
the deterministic action (the mean of the Gaussian; what ``LoadedPolicy.act`` writes). Its
input layout, the action-to-joint-target map and the policy's provenance are stored in the
file itself (:func:`deployment_metadata`, JSON): the ONNX model's ``metadata_props["sparsevis"]``
and TorchScript's extra file ``sparsevis.json`` (``torch.jit.load(path, _extra_files=...)``).

Input ``obs`` ``[batch, 37 + n_rays]``: the proprioception in the order of
:data:`PROPRIO_FIELDS` (``sparsevis/envs/task.py``), then the rays in metres, near to far
along the fan as the env emits them, after clipping to the sensor range (0.1-8 m; the graph
clamps them again, so +inf for "no hit" is accepted). A blind policy reads the proprioception
alone. Output ``action`` ``[batch, 12]``: joint-target offsets, ``target = nominal_pose +
action_scale * clip(action, -action_clip, action_clip)`` rad, joints in ``JOINT_NAMES`` order,
tracked by a PD loop (``kp``, ``kd``) at ``control_dt``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

if __name__ == "__main__":  # exporting renders nothing: no GL backend, no GLFW warning without a display
    os.environ.setdefault("MUJOCO_GL", "disable")

import torch  # noqa: E402
from torch import nn  # noqa: E402

from sparsevis.policy import LoadedPolicy, NormalisedMLP, load_policy  # noqa: E402
from sparsevis.schema.rules import check_rules, ruled  # noqa: E402

FORMATS = ("onnx", "torchscript")
DEPLOYED_FORMAT = "sparsevis-deployed-policy/1"
METADATA_KEY = "sparsevis"  # ONNX metadata_props key; TorchScript extra file METADATA_KEY + ".json"


@dataclass(frozen=True)
class Exportable:
    """What :func:`export` takes (checked by the schema's walker): a format it writes, and a policy
    whose graph it can build (the proprioception, then the rays or nothing)."""

    fmt: str = ruled("onnx", choices=FORMATS)
    obs_keys: Any = ruled(None, choices=(["proprio", "rays"], ["proprio"]))


def _proprio_fields() -> tuple[str, ...]:
    from sparsevis.envs.robot import JOINT_NAMES

    return (
        "base_height",
        "gravity_x",
        "gravity_y",
        "gravity_z",
        "yaw_error",
        "vel_error_x",
        "vel_error_y",
        *(f"q_{j}" for j in JOINT_NAMES),
        "base_lin_vel_x",
        "base_lin_vel_y",
        "base_lin_vel_z",
        "base_ang_vel_x",
        "base_ang_vel_y",
        "base_ang_vel_z",
        *(f"qdot_{j}" for j in JOINT_NAMES),
    )


#: Names of the 37 proprioceptive inputs, in the env's order (the table of ``envs/task.py``):
#: gravity_* is the world z axis in the base frame; velocity errors are v_ref - v in the heading
#: frame; base velocities are in the base frame.
PROPRIO_FIELDS = _proprio_fields()


class DeployedPolicy(nn.Module):
    """``obs [batch, D] -> action [batch, 12]``: clamp the rays, normalise, MLP mean.

    ``mean_net`` is the policy's own :class:`NormalisedMLP` (normaliser included), so the
    exported graph computes what the actor's ``loc`` is."""

    def __init__(self, mean_net: NormalisedMLP, ray_start: int | None, ray_low: float, ray_high: float):
        super().__init__()
        self.mean_net = mean_net
        self.ray_start, self.ray_low, self.ray_high = ray_start, float(ray_low), float(ray_high)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        if self.ray_start is not None:
            obs = torch.cat(
                [obs[..., : self.ray_start], obs[..., self.ray_start :].clamp(self.ray_low, self.ray_high)], dim=-1
            )
        return self.mean_net(obs)


def _mean_net(policy: LoadedPolicy) -> NormalisedMLP:
    nets = [m for m in policy.actor.modules() if isinstance(m, NormalisedMLP)]
    if len(nets) != 1:
        raise ValueError(f"policy {policy.path!r}: expected one mean network in the actor, found {len(nets)}")
    return nets[0]


def _ray_clip(policy: LoadedPolicy) -> tuple[float, float]:
    return float(policy.transforms.clip.low), float(policy.transforms.clip.high)


def deployed_module(policy: LoadedPolicy) -> DeployedPolicy:
    """The ``obs -> action`` module of a loaded policy (eval mode, no gradients)."""
    keys = policy.obs_keys
    check_rules(Exportable, {"obs_keys": keys}, f"policy {policy.path!r}")
    low, high = _ray_clip(policy)
    module = DeployedPolicy(_mean_net(policy), len(PROPRIO_FIELDS) if "rays" in keys else None, low, high)
    return module.eval().requires_grad_(False)


def input_dim(policy: LoadedPolicy) -> int:
    return len(PROPRIO_FIELDS) + (policy.env.sensor.n_rays if "rays" in policy.obs_keys else 0)


def deployment_metadata(policy: LoadedPolicy, name: str) -> dict:
    """What a deployer needs besides the weights: input layout, action map, provenance."""
    from sparsevis.envs.robot import JOINT_NAMES

    env, robot, sensor = policy.env, policy.env.robot, policy.env.sensor
    low, high = _ray_clip(policy)
    layout = [{"key": "proprio", "start": 0, "stop": len(PROPRIO_FIELDS), "fields": list(PROPRIO_FIELDS)}]
    if "rays" in policy.obs_keys:
        n = sensor.n_rays
        layout.append(
            {
                "key": "rays",
                "start": len(PROPRIO_FIELDS),
                "stop": len(PROPRIO_FIELDS) + n,
                "unit": "m",
                "clip": [low, high],
                "n_rays": n,
                "fov_deg": float(sensor.fov_deg),
                "origin_in_base_frame_m": [float(v) for v in sensor.position],
                "note": "distances along the vertical fan in the env's order, clipped to clip "
                "(the graph clamps them again: +inf for no hit is accepted)",
            }
        )
    meta = {k: v for k, v in (policy.meta or {}).items() if isinstance(v, (str, int, float, bool)) or v is None}
    return {
        "format": DEPLOYED_FORMAT,
        "policy": name,
        "input": {"name": "obs", "shape": ["batch", input_dim(policy)], "dtype": "float32", "layout": layout},
        "output": {
            "name": "action",
            "shape": ["batch", len(JOINT_NAMES)],
            "dtype": "float32",
            "meaning": "deterministic action (the policy mean); joint target (rad) = nominal_pose + "
            "action_scale * clip(action, -action_clip, action_clip)",
            "joint_names": list(JOINT_NAMES),
            "nominal_pose": [float(v) for v in robot.nominal_pose],
            "action_scale": float(robot.action_scale),
            "action_clip": float(robot.action_clip),
            "kp": float(robot.kp),
            "kd": float(robot.kd),
            "torque_limit": float(robot.torque_limit),
            "control_dt": float(env.control_dt),
        },
        "provenance": meta,
    }


def _example_input(policy: LoadedPolicy) -> torch.Tensor:
    return torch.zeros(2, input_dim(policy))


def export_onnx(module: DeployedPolicy, example: torch.Tensor, metadata: dict, out: Path) -> None:
    """One ONNX file (weights inside, dynamic batch), ``metadata`` as JSON in its
    ``metadata_props``."""
    import onnx

    batch = torch.export.Dim("batch", min=1)
    program = torch.onnx.export(
        module,
        (example,),
        input_names=["obs"],
        output_names=["action"],
        dynamo=True,
        dynamic_shapes=({0: batch},),
        external_data=False,
        verbose=False,
    )
    model = program.model_proto
    model.doc_string = (
        f"sparsevis policy {metadata['policy']}: obs -> deterministic action (see metadata '{METADATA_KEY}')"
    )
    entry = model.metadata_props.add()
    entry.key, entry.value = METADATA_KEY, json.dumps(metadata)
    onnx.checker.check_model(model)
    onnx.save_model(model, str(out))


def export_torchscript(module: DeployedPolicy, example: torch.Tensor, metadata: dict, out: Path) -> None:
    """A traced TorchScript module, ``metadata`` as its extra file ``sparsevis.json``."""
    traced = torch.jit.trace(module, (example,))
    torch.jit.save(traced, str(out), _extra_files={f"{METADATA_KEY}.json": json.dumps(metadata)})


def export(policy: str | os.PathLike, fmt: str, out: str | os.PathLike, *, overwrite: bool = False) -> Path:
    """Export ``policy`` (a shipped name, policy file, checkpoint or run directory) as ``fmt``
    (``onnx`` | ``torchscript``) to the file ``out``; returns its path."""
    check_rules(Exportable, {"fmt": fmt}, "export")
    out = Path(out)
    if out.exists() and not overwrite:
        raise FileExistsError(f"{str(out)!r} exists; choose another --out or pass --overwrite")
    loaded = load_policy(policy)
    name = Path(str(policy)).name.removesuffix(".pt") or str(policy)
    module = deployed_module(loaded)
    metadata = deployment_metadata(loaded, name)
    out.parent.mkdir(parents=True, exist_ok=True)
    writer = export_onnx if fmt == "onnx" else export_torchscript
    with torch.no_grad():
        writer(module, _example_input(loaded), metadata, out)
    return out


def read_metadata(path: str | os.PathLike) -> dict:
    """The :func:`deployment_metadata` stored in an exported file (ONNX or TorchScript)."""
    path = str(path)
    if path.endswith(".onnx"):
        import onnx

        props = {p.key: p.value for p in onnx.load(path, load_external_data=False).metadata_props}
        return json.loads(props[METADATA_KEY])
    files = {f"{METADATA_KEY}.json": ""}
    torch.jit.load(path, _extra_files=files)
    return json.loads(files[f"{METADATA_KEY}.json"])


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m sparsevis.export",
        description="Export a policy as one ONNX or TorchScript graph (obs -> action).",
    )
    parser.add_argument("policy", help="a shipped policy's name, a policy file, a checkpoint or a run directory")
    parser.add_argument("--format", required=True, choices=FORMATS)
    parser.add_argument("--out", required=True, help="the file to write")
    parser.add_argument("--overwrite", action="store_true", help="replace an existing --out")
    args = parser.parse_args(argv)
    try:
        out = export(args.policy, args.format, args.out, overwrite=args.overwrite)
    except (FileNotFoundError, FileExistsError, ValueError) as err:
        print(f"sparsevis.export: error: {err}", file=sys.stderr)
        return 2
    meta = read_metadata(out)
    print(
        f"wrote {out} ({args.format}): {meta['input']['name']} {meta['input']['shape']} -> "
        f"{meta['output']['name']} {meta['output']['shape']}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
