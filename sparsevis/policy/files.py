"""Policy files: what ``save_checked(policy_payload(...))`` writes and ``load_policy`` reads --
the network weights (normaliser included), the policy config, the env and sensor-pipeline
configs it was trained with, and metadata (stage, frames, wall time, seed, commit). Training
checkpoints embed one under ``"policy"``, so either loads; both carry a checksum and load
weights-only (``sparsevis/checkpoint.py``). ``export_policy`` writes a directory as
``policies/`` holds the shipped ones."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Mapping

import torch
from tensordict import TensorDictBase
from torchrl.envs.utils import ExplorationType, set_exploration_type

from sparsevis.checkpoint import IntegrityError, load_checked, save_checked
from sparsevis.schema import EnvConfig, TransformsConfig, typed

from .networks import NormalisedMLP, actor_obs_keys, build_actor_critic, network_config, observation_dims

POLICY_FORMAT = "sparsevis-policy/1"


def policy_payload(actor, critic, policy_cfg, env_cfg, transforms_cfg, meta) -> dict:
    """A policy file's contents: the networks' state dicts, the plain configs and ``meta``."""
    if dataclasses.is_dataclass(policy_cfg):
        policy_cfg = dataclasses.asdict(policy_cfg)
    return {
        "format": POLICY_FORMAT,
        "actor": actor.state_dict(),
        "critic": critic.state_dict(),
        "policy_cfg": dict(policy_cfg),
        "env_cfg": env_cfg,
        "transforms_cfg": transforms_cfg,
        "meta": dict(meta),
    }


class LoadedPolicy:
    """A policy read from a file: ``act(td)`` writes deterministic actions (the mean).

    Attributes: ``actor``, ``critic``, ``config`` (the networks' ``NetworkPolicyConfig``),
    ``env`` and ``transforms`` (the env and sensor-pipeline configs it was trained with, as
    the schema's ``EnvConfig`` and ``TransformsConfig``: merged over today's schema, so a file
    saved before a key existed gets its default, and checked once here), the file's plain
    ``policy_cfg``, ``env_cfg`` and ``transforms_cfg`` (as saved, for writing them out again),
    ``meta`` (stage, frames, wall_time_s, seed, commit, ...), ``path``.
    """

    def __init__(self, payload: Mapping, path: str):
        self.path = path
        self.policy_cfg = payload["policy_cfg"]
        self.config = network_config(self.policy_cfg)
        self.env_cfg = payload["env_cfg"]
        self.transforms_cfg = payload["transforms_cfg"]
        self.env: EnvConfig = typed(EnvConfig, self.env_cfg, f"policy {path!r}: env")
        self.transforms: TransformsConfig = typed(TransformsConfig, self.transforms_cfg, f"policy {path!r}: transforms")
        self.meta = payload.get("meta", {})
        from sparsevis.envs.batched import N_ACTIONS

        self.actor, self.critic, self.norm = build_actor_critic(
            self.config,
            observation_dims(self.env.sensor.n_rays, self.env.privileged_obs, self.transforms.history.frames),
            N_ACTIONS,
        )
        try:
            self.actor.load_state_dict(payload["actor"])
            self.critic.load_state_dict(payload["critic"])
        except RuntimeError as err:
            raise ValueError(
                f"checkpoint {path!r} does not match its own policy config {self.policy_cfg}: {err}"
            ) from err
        self.actor.eval()

    @property
    def obs_keys(self) -> list[str]:
        """What the actor reads (``obs_keys``, then a teacher's ``actor_extra_keys``)."""
        return actor_obs_keys(self.config)

    @torch.no_grad()
    def act(self, td: TensorDictBase) -> TensorDictBase:
        with set_exploration_type(ExplorationType.DETERMINISTIC):
            return self.actor(td)

    __call__ = act

    @torch.no_grad()
    def act_rows(self, td: TensorDictBase) -> TensorDictBase:
        """``act`` on each batch row alone: a row's actions are then bit-identical whatever
        batch it sits in (a batched matrix product rounds differently for other batch sizes,
        which would make an evaluation episode depend on ``batch_envs``)."""
        td = self.act(td)
        if td.batch_size[0] <= 1:
            return td
        # The deterministic action is the mean, the loc network's output: rerun it row by row.
        net = next(m for m in self.actor.modules() if isinstance(m, NormalisedMLP))
        obs = [td.get(k) for k in self.obs_keys]
        loc = torch.cat([net(*(o[i : i + 1] for o in obs)) for i in range(td.batch_size[0])])
        td.set("loc", loc)
        td.set("action", loc.clone())
        return td


def export_policy(src: str | os.PathLike, dest: str | os.PathLike, *, description: str = "") -> Path:
    """Write a self-contained policy directory, as ``policies/`` holds them: ``policy.pt`` (the
    policy file of ``src``, a policy file or training checkpoint), ``config.yaml`` (its policy,
    env and sensor configs and meta) and ``README.md`` (``description`` and the provenance).
    An existing ``dest`` is refused: nothing shipped is overwritten."""
    from omegaconf import OmegaConf

    dest = Path(dest)
    if dest.exists():
        raise FileExistsError(f"{str(dest)!r} exists; export to a new directory")
    policy = load_policy(src)  # validates the file (and its checksum) before anything is written
    payload = load_checked(policy.path)
    payload = payload.get("policy", payload)
    dest.mkdir(parents=True)
    save_checked(payload, dest / "policy.pt")
    configs = {
        "policy": policy.policy_cfg,
        "env": policy.env_cfg,
        "transforms": policy.transforms_cfg,
        "meta": policy.meta,
    }
    (dest / "config.yaml").write_text(OmegaConf.to_yaml(OmegaConf.create(configs)))
    meta = policy.meta
    hours = float(meta.get("wall_time_s", float("nan"))) / 3600.0
    lines = [
        f"# {dest.name}",
        "",
        description.strip(),
        "",
        f"- stage: {meta.get('stage')}; frames: {meta.get('frames'):,}; wall-clock: {hours:.2f} h; "
        f"seed: {meta.get('seed')}; commit: {meta.get('commit')}",
        f"- observations: {', '.join(policy.obs_keys)}; load: `sparsevis.load_policy({dest.name!r})`; "
        f"evaluate: `python -m sparsevis.evaluate checkpoint={dest.name} study=table3`",
    ]
    for rec in meta.get("stage_history") or []:
        lines.append(
            f"- stage {rec.get('stage')}: {rec.get('frames'):,} frames, ended by "
            f"{rec.get('reason')} (noise {rec.get('noise')})"
        )
    (dest / "README.md").write_text("\n".join(line for line in lines) + "\n")
    return dest


def shipped_policies() -> dict[str, Path]:
    """The policies shipped with the package: name -> directory holding ``policy.pt``.

    They are the repository's ``policies/``, installed as the package ``sparsevis.policies``
    (like ``conf/``), so ``load_policy("<name>")`` works from any install and any directory.
    """
    from importlib.resources import files

    try:
        root = files("sparsevis.policies")
    except ModuleNotFoundError:
        return {}
    return {
        entry.name: Path(str(entry))
        for entry in sorted(root.iterdir(), key=lambda e: e.name)
        if entry.is_dir() and (entry / "policy.pt").is_file()
    }


def load_policy(path: str | os.PathLike) -> LoadedPolicy:
    """Load a policy file, a training checkpoint, a directory holding either, or a shipped
    policy by name (:func:`shipped_policies`); clear errors for a missing or foreign file."""
    path = str(path)
    if not os.path.exists(path) and os.sep not in path:
        shipped = shipped_policies()
        if path in shipped:
            path = str(shipped[path])
        else:
            raise FileNotFoundError(
                f"checkpoint {path!r} does not exist; shipped policies: {', '.join(shipped) or 'none'}"
            )
    if os.path.isdir(path):
        for candidate in ("policy.pt", "checkpoints/last.pt"):
            if os.path.exists(os.path.join(path, candidate)):
                path = os.path.join(path, candidate)
                break
        else:
            raise FileNotFoundError(f"checkpoint directory {path!r} holds neither policy.pt nor checkpoints/last.pt")
    if not os.path.exists(path):
        raise FileNotFoundError(f"checkpoint {path!r} does not exist")
    try:
        payload = load_checked(path)  # weights only, checksum verified
    except IntegrityError as err:
        raise IntegrityError(f"checkpoint {err}") from err
    if isinstance(payload, Mapping) and "policy" in payload:
        payload = payload["policy"]
    if not isinstance(payload, Mapping) or payload.get("format") != POLICY_FORMAT:
        raise ValueError(f"checkpoint {path!r} is not a sparsevis policy (expected format {POLICY_FORMAT!r})")
    return LoadedPolicy(payload, path)
