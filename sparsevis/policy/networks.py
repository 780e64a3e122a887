"""The policy and value networks of Table II and the observation normaliser they share:
MLPs [128, 256, 128] with LeakyReLU, a state-independent learnable action std with a floor
(0.2, the paper's minimum policy noise), Gaussian actions. Inputs are the concatenation of
``obs_keys`` after a running mean/std normaliser that lives inside the networks (so every
collector worker shares its statistics and they are saved with the weights); the critic's own
inputs (``critic_obs_keys`` beyond ``obs_keys``, e.g. privileged terrain features) and a
teacher's (``actor_extra_keys``) have a normaliser of their own."""

from __future__ import annotations

import math
from typing import Mapping, Sequence

import torch
from tensordict.nn import AddStateIndependentNormalScale, TensorDictModule, TensorDictSequential
from torch import nn
from torchrl.modules import IndependentNormal, ProbabilisticActor, ValueOperator

from sparsevis.schema import NetworkPolicyConfig, retyped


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


def network_config(cfg: Mapping | NetworkPolicyConfig) -> NetworkPolicyConfig:
    """A network's config as its schema's dataclass (a policy file's plain ``policy_cfg`` typed
    and held to ``NetworkPolicyConfig``'s rules: 0 < min_std <= init_std, ...); an instance is
    returned as it is."""
    return retyped(NetworkPolicyConfig, cfg, "policy")


def critic_obs_keys(config: NetworkPolicyConfig) -> list[str]:
    """The value function's inputs: ``critic_obs_keys``, or the policy's ``obs_keys``."""
    return list(config.critic_obs_keys or config.obs_keys)


def actor_obs_keys(config: NetworkPolicyConfig) -> list[str]:
    """The actor's inputs: ``obs_keys``, then ``actor_extra_keys`` (a teacher's privileged
    features, the sensor pipeline's ray history)."""
    return [*config.obs_keys, *config.actor_extra_keys]


def _check_inputs(config: NetworkPolicyConfig, obs_dims: Mapping[str, int]) -> None:
    for name, names in (("obs_keys", actor_obs_keys(config)), ("critic_obs_keys", critic_obs_keys(config))):
        missing = [k for k in names if k not in obs_dims]
        if missing:
            hint = " (privileged needs env.privileged_obs=true: +critic=privileged)" if "privileged" in missing else ""
            raise ValueError(
                f"policy.{name}={names} names {missing}, not among the env's observations {sorted(obs_dims)}{hint}"
            )


def build_actor_critic(config: NetworkPolicyConfig, obs_dims: Mapping[str, int], n_actions: int):
    """(actor, critic, normaliser) of ``conf/policy``'s networks.

    Args:
        config: the networks' config (``network_config`` types a policy file's).
        obs_dims: the width of each observation the env emits (``observation_dims``).
        n_actions: the action's width.
    """
    if not isinstance(config, NetworkPolicyConfig):
        raise TypeError(
            f"build_actor_critic takes a NetworkPolicyConfig (network_config(...)), got {type(config).__name__}"
        )
    _check_inputs(config, obs_dims)
    keys, value_keys = list(config.obs_keys), critic_obs_keys(config)
    in_dim = sum(obs_dims[k] for k in keys)
    hidden, min_std, init_std = list(config.hidden), float(config.min_std), float(config.init_std)
    norm = RunningObsNorm(in_dim)
    extra = value_keys[len(keys) :]
    extra_dim = sum(obs_dims[k] for k in extra)
    extra_norm = RunningObsNorm(extra_dim) if extra else None  # the critic's own inputs (and a teacher's)
    actor_net = (
        NormalisedMLP(norm, in_dim + extra_dim, hidden, n_actions, 0.01, extra_norm, len(keys))
        if config.actor_extra_keys
        else NormalisedMLP(norm, in_dim, hidden, n_actions, 0.01)
    )
    loc_net = TensorDictModule(actor_net, in_keys=actor_obs_keys(config), out_keys=["loc"])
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


def action_std_parameter(actor: nn.Module) -> nn.Parameter:
    """The learnable log-std of the actor's action distribution."""
    for module in actor.modules():
        if isinstance(module, AddStateIndependentNormalScale):
            return module.state_independent_scale
    raise ValueError("actor has no state-independent scale")


def policy_noise(actor: nn.Module, min_std: float) -> float:
    """The paper's policy noise: the action std averaged over action dimensions."""
    return float(action_std_parameter(actor).detach().exp().clamp_min(min_std).mean())
