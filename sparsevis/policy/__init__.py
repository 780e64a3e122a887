"""The learned policy: its networks and normaliser (``networks``), networks widened for new
inputs (``widening``), policy files and the shipped policies (``files``), and snapshot
averaging (``averaging``). The names below are the package's API."""

from .averaging import average_payloads
from .files import POLICY_FORMAT, LoadedPolicy, export_policy, load_policy, policy_payload, shipped_policies
from .networks import (
    NormalisedMLP,
    RunningObsNorm,
    action_std_parameter,
    actor_obs_keys,
    build_actor_critic,
    critic_extra_norm,
    critic_obs_keys,
    env_observation_dims,
    network_config,
    observation_dims,
    policy_noise,
)
from .widening import load_widened, widened_critic_state, widened_state, zero_padded_columns

__all__ = [
    "POLICY_FORMAT",
    "LoadedPolicy",
    "NormalisedMLP",
    "RunningObsNorm",
    "action_std_parameter",
    "actor_obs_keys",
    "average_payloads",
    "build_actor_critic",
    "critic_extra_norm",
    "critic_obs_keys",
    "env_observation_dims",
    "export_policy",
    "load_policy",
    "load_widened",
    "network_config",
    "observation_dims",
    "policy_noise",
    "policy_payload",
    "shipped_policies",
    "widened_critic_state",
    "widened_state",
    "zero_padded_columns",
]
