"""Policy and value networks, the observation normaliser they share, and policy files.

Architecture (Table II): MLPs [128, 256, 128] with LeakyReLU for the policy and the value
function, a state-independent learnable action std with a floor (0.2, the paper's minimum
policy noise), Gaussian actions. Inputs are the concatenation of ``obs_keys`` -- the
perceptual policy reads ``("proprio", "rays")``, the blind baseline ``("proprio",)`` -- after
a running mean/std normaliser that lives inside the networks, so one set of statistics is
shared by every collector worker (it travels with the weights) and is saved with them.
``critic_obs_keys`` (not the paper's; default: ``obs_keys``) gives the value function inputs
the policy does not read, e.g. the env's ``privileged`` terrain features (an asymmetric
critic): they follow ``obs_keys`` and have a normaliser of their own.

A *policy file* is what ``save_checked(policy_payload(...))`` writes and ``load_policy`` reads: the network
weights (normaliser included), the policy config, the env and sensor-pipeline configs it
was trained with, and metadata (stage, frames, wall time, seed, commit). Training
checkpoints embed one under ``"policy"``, so either can be loaded. Both carry a checksum and
load weights-only (``sparsevis/checkpoint.py``).
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Mapping, Sequence

import torch
from tensordict import TensorDictBase
from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.envs.utils import ExplorationType, set_exploration_type
from torchrl.modules import IndependentNormal, ProbabilisticActor, ValueOperator

from sparsevis.checkpoint import IntegrityError, atomic_save, load_checked, save_checked  # noqa: F401 - re-exported
from sparsevis.schema import EnvConfig, NetworkPolicyConfig, TransformsConfig, check_rules, checked

POLICY_FORMAT = "sparsevis-policy/1"


class RunningObsNorm(nn.Module):
    """Running mean/variance of observations (parallel Welford merge), applied as
    ``clamp((x - mean) / sqrt(var + eps), -clip, clip)``. Updated explicitly by the trainer
    with ``update(batch)``; frozen otherwise."""

    def __init__(self, dim: int, clip: float = 10.0, eps: float = 1e-8):
        super().__init__()
        self.register_buffer("mean", torch.zeros(dim))
        self.register_buffer("var", torch.ones(dim))
        self.register_buffer("count", torch.tensor(0.0))
        self.clip, self.eps = clip, eps

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        x = x.reshape(-1, x.shape[-1]).to(self.mean)
        n = float(x.shape[0])
        if n == 0:
            return
        b_mean, b_var = x.mean(0), x.var(0, unbiased=False)
        total = self.count + n
        delta = b_mean - self.mean
        self.mean += delta * n / total
        self.var.copy_((self.var * self.count + b_var * n + delta.pow(2) * self.count * n / total) / total)
        self.count.copy_(total)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return ((x - self.mean) / torch.sqrt(self.var + self.eps)).clamp(-self.clip, self.clip)


def mlp(in_dim: int, hidden: Sequence[int], out_dim: int, out_gain: float) -> nn.Sequential:
    layers: list[nn.Module] = []
    for h in hidden:
        layers += [nn.Linear(in_dim, h), nn.LeakyReLU()]
        in_dim = h
    last = nn.Linear(in_dim, out_dim)
    nn.init.orthogonal_(last.weight, gain=out_gain)
    nn.init.zeros_(last.bias)
    return nn.Sequential(*layers, last)


class NormalisedMLP(nn.Module):
    """Concatenate inputs -> shared normaliser -> MLP.

    With ``extra_norm``, the inputs after the first ``n_shared`` are the critic's own (inputs
    the policy does not read) and are normalised by ``extra_norm`` instead."""

    def __init__(
        self,
        norm: RunningObsNorm,
        in_dim: int,
        hidden: Sequence[int],
        out_dim: int,
        out_gain: float,
        extra_norm: RunningObsNorm | None = None,
        n_shared: int = 0,
    ):
        super().__init__()
        self.norm = norm
        if extra_norm is not None:  # registered only when used: the paper's state dicts stay as they were
            self.extra_norm = extra_norm
        self.n_shared = n_shared
        self.net = mlp(in_dim, hidden, out_dim, out_gain)

    def forward(self, *obs: torch.Tensor) -> torch.Tensor:
        if not hasattr(self, "extra_norm"):
            return self.net(self.norm(torch.cat(obs, dim=-1)))
        shared, extra = obs[: self.n_shared], obs[self.n_shared :]
        return self.net(
            torch.cat([self.norm(torch.cat(shared, dim=-1)), self.extra_norm(torch.cat(extra, dim=-1))], dim=-1)
        )


def env_observation_dims(env_cfg: Mapping, transforms_cfg: Mapping | None = None) -> dict[str, int]:
    """Width of each observation the env and its sensor pipeline emit (``proprio``, ``rays``,
    ...) for plain configs (a policy file's; saved policies predate ``history``)."""
    frames = int(((transforms_cfg or {}).get("history") or {}).get("frames", 0))
    return observation_dims(int(env_cfg["sensor"]["n_rays"]), bool(env_cfg.get("privileged_obs", False)), frames)


def observation_dims(n_rays: int, privileged: bool, history_frames: int = 0) -> dict[str, int]:
    """Width of each observation an env with ``n_rays`` rays emits (``proprio``, ``rays``, and
    ``privileged`` where the env emits the privileged features), and ``ray_history`` where
    the sensor pipeline keeps ``history_frames`` earlier readings."""
    from sparsevis.envs.privileged import PRIVILEGED_DIM
    from sparsevis.envs.task import PROPRIO_DIM
    from sparsevis.transforms.history import HISTORY_KEY, history_width

    dims = {"proprio": PROPRIO_DIM, "rays": n_rays}
    if privileged:
        dims["privileged"] = PRIVILEGED_DIM
    if history_frames > 0:
        dims[HISTORY_KEY] = history_width(n_rays, history_frames)
    return dims


def critic_obs_keys(policy_cfg: Mapping) -> list[str]:
    """The value function's inputs: ``policy.critic_obs_keys``, or the policy's ``obs_keys``."""
    return list(policy_cfg.get("critic_obs_keys") or policy_cfg["obs_keys"])


def actor_obs_keys(policy_cfg: Mapping) -> list[str]:
    """The actor's inputs: ``obs_keys``, then ``actor_extra_keys`` (a teacher's privileged
    features; saved policies predate the key)."""
    return [*policy_cfg["obs_keys"], *policy_cfg.get("actor_extra_keys", ())]


def build_actor_critic(policy_cfg: Mapping, obs_dims: Mapping[str, int], n_actions: int):
    """(actor, critic, normaliser) from ``conf/policy``.

    ``policy_cfg`` keys: ``obs_keys``, ``hidden``, ``init_std``, ``min_std``, and optionally
    ``critic_obs_keys``.
    """
    keys, value_keys = list(policy_cfg["obs_keys"]), critic_obs_keys(policy_cfg)
    for name, names in (("obs_keys", actor_obs_keys(policy_cfg)), ("critic_obs_keys", value_keys)):
        missing = [k for k in names if k not in obs_dims]
        if missing:
            hint = " (privileged needs env.privileged_obs=true: +critic=privileged)" if "privileged" in missing else ""
            raise ValueError(
                f"policy.{name}={names} names {missing}, not among the env's observations {sorted(obs_dims)}{hint}"
            )
    check_rules(NetworkPolicyConfig, policy_cfg, "policy")  # a policy file's config too: 0 < min_std <= init_std, ...
    in_dim = sum(obs_dims[k] for k in keys)
    hidden = list(policy_cfg["hidden"])
    min_std, init_std = float(policy_cfg["min_std"]), float(policy_cfg["init_std"])
    norm = RunningObsNorm(in_dim)
    extra = value_keys[len(keys) :]
    extra_dim = sum(obs_dims[k] for k in extra)
    extra_norm = RunningObsNorm(extra_dim) if extra else None  # the critic's own inputs (and a teacher's)
    actor_extra = list(policy_cfg.get("actor_extra_keys", ()))
    actor_net = (
        NormalisedMLP(norm, in_dim + extra_dim, hidden, n_actions, 0.01, extra_norm, len(keys))
        if actor_extra
        else NormalisedMLP(norm, in_dim, hidden, n_actions, 0.01)
    )
    loc_net = TensorDictModule(actor_net, in_keys=actor_obs_keys(policy_cfg), out_keys=["loc"])
    scale = TensorDictModule(
        AddStateIndependentNormalScale(n_actions, scale_mapping="exp", scale_lb=min_std, init_value=math.log(init_std)),
        in_keys=["loc"],
        out_keys=["loc", "scale"],
    )
    actor = ProbabilisticActor(
        TensorDictSequential(loc_net, scale),
        in_keys=["loc", "scale"],
        distribution_class=IndependentNormal,
        return_log_prob=True,
    )
    critic = ValueOperator(
        NormalisedMLP(norm, in_dim + extra_dim, hidden, 1, 1.0, extra_norm, len(keys)),
        in_keys=value_keys,
    )
    return actor, critic, norm


def critic_extra_norm(critic: nn.Module) -> RunningObsNorm | None:
    """The normaliser of the critic's own inputs (``critic_obs_keys`` beyond ``obs_keys``)."""
    for module in critic.modules():
        if isinstance(module, NormalisedMLP):
            return getattr(module, "extra_norm", None)
    return None


def zero_padded_columns(value: torch.Tensor, shape: torch.Size) -> torch.Tensor:
    """``value`` in the leading columns of zeros of ``shape``: a first layer's weights (or
    their optimiser moments) with columns for new inputs."""
    out = torch.zeros(shape, dtype=value.dtype, device=value.device)
    out[:, : value.shape[1]] = value
    return out


def widened_state(source: Mapping[str, torch.Tensor], network: nn.Module) -> dict:
    """``network``'s state dict built from a ``source`` network that read only the first of its
    inputs (a critic from a policy without ``critic_obs_keys``, a teacher's actor from one
    without ``actor_extra_keys``): the source's weights, with zero weights on the new inputs, so
    the network computes exactly what the source did; the new inputs' normaliser starts fresh."""
    state = network.state_dict()
    first = next(k for k in state if k.endswith("net.0.weight"))
    for key, value in source.items():
        if key == first:
            state[key] = zero_padded_columns(value, state[key].shape)
        elif key in state:
            state[key] = value.clone()
    return state


#: The name the asymmetric critic's callers use.
widened_critic_state = widened_state


def load_widened(network: nn.Module, state: Mapping, source_keys: Sequence[str], keys: Sequence[str]) -> bool:
    """Load ``state``, of a network that read ``source_keys``, into ``network``, which reads
    ``keys``: as it is where they agree, widened (``widened_state``) where ``keys`` are
    ``source_keys`` followed by new inputs; ``ValueError`` naming both otherwise. Returns
    whether it widened."""
    source_keys, keys = list(source_keys), list(keys)
    if keys == source_keys:
        network.load_state_dict(state)
        return False
    if keys[: len(source_keys)] != source_keys:
        raise ValueError(f"reads {source_keys}, this run's reads {keys}")
    network.load_state_dict(widened_state(state, network))
    return True


def action_std_parameter(actor: nn.Module) -> nn.Parameter:
    """The learnable log-std of the actor's action distribution."""
    for module in actor.modules():
        if isinstance(module, AddStateIndependentNormalScale):
            return module.state_independent_scale
    raise ValueError("actor has no state-independent scale")


def policy_noise(actor: nn.Module, min_std: float) -> float:
    """The paper's policy noise: the action std averaged over action dimensions."""
    return float(action_std_parameter(actor).detach().exp().clamp_min(min_std).mean())


def policy_payload(actor, critic, policy_cfg, env_cfg, transforms_cfg, meta) -> dict:
    return {
        "format": POLICY_FORMAT,
        "actor": actor.state_dict(),
        "critic": critic.state_dict(),
        "policy_cfg": dict(policy_cfg),
        "env_cfg": env_cfg,
        "transforms_cfg": transforms_cfg,
        "meta": dict(meta),
    }


def average_payloads(payloads: Sequence[Mapping], names: Sequence[str]) -> dict:
    """One policy file's payload whose networks are the element-wise mean of ``payloads``' (the
    snapshots of one run: weights, biases, the noise scale and the observation normaliser's
    statistics), as stochastic weight averaging does (Izmailov et al. 2018); configs and the
    last payload's meta are kept, with ``meta["averaged_from"]`` naming the inputs.

    Args:
        payloads: policy-file payloads (``load_checked``) of one architecture and config.
        names: what to call each in an error and in ``averaged_from`` (their paths).

    Raises:
        ValueError: fewer than two payloads, or one whose configs or tensors' names and shapes
            differ from the first's (naming it and the key).
    """
    if len(payloads) < 2 or len(payloads) != len(names):
        raise ValueError(f"average_payloads needs two or more payloads with a name each, got {len(payloads)}")
    first, configs = payloads[0], [_comparable_configs(p) for p in payloads]
    for payload, config, name in zip(payloads[1:], configs[1:], names[1:]):
        for key, value in config.items():
            if value != configs[0][key]:
                raise ValueError(f"{name!r}: its {key} differs from {names[0]!r}'s; only one run's snapshots average")
        for net in ("actor", "critic"):
            shapes = {k: tuple(v.shape) for k, v in payload[net].items()}
            if shapes != {k: tuple(v.shape) for k, v in first[net].items()}:
                raise ValueError(f"{name!r}: its {net}'s tensors differ in names or shapes from {names[0]!r}'s")
    out = {key: payloads[-1][key] for key in ("format", "policy_cfg", "env_cfg", "transforms_cfg")}
    for net in ("actor", "critic"):
        out[net] = {
            k: torch.stack([p[net][k].double() for p in payloads]).mean(0).to(v.dtype) for k, v in first[net].items()
        }
    out["meta"] = {**payloads[-1].get("meta", {}), "averaged_from": list(names)}
    return out


def _comparable_configs(payload: Mapping) -> dict:
    """A policy file's configs merged over their schemas, so that a snapshot saved before a key
    existed compares equal to a later one of the same run (the key's default is its behaviour)."""
    return {
        "format": payload.get("format"),
        "policy_cfg": dict(payload["policy_cfg"]),
        "env_cfg": checked(EnvConfig, payload["env_cfg"], "env"),
        "transforms_cfg": checked(TransformsConfig, payload["transforms_cfg"], "transforms"),
    }


class LoadedPolicy:
    """A policy read from a file: ``act(td)`` writes deterministic actions (the mean).

    Attributes: ``actor``, ``critic``, ``policy_cfg``, ``env_cfg``, ``transforms_cfg``,
    ``meta`` (stage, frames, wall_time_s, seed, commit, ...), ``path``.
    """

    def __init__(self, payload: Mapping, path: str):
        self.path = path
        self.policy_cfg = payload["policy_cfg"]
        self.env_cfg = payload["env_cfg"]
        self.transforms_cfg = payload["transforms_cfg"]
        self.meta = payload.get("meta", {})
        from sparsevis.envs.batched import N_ACTIONS

        self.actor, self.critic, self.norm = build_actor_critic(
            self.policy_cfg, env_observation_dims(self.env_cfg, self.transforms_cfg), N_ACTIONS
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
        return actor_obs_keys(self.policy_cfg)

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
