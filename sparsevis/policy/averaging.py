"""The element-wise mean of one run's snapshots as one policy file (stochastic weight
averaging, Izmailov et al. 2018)."""

from __future__ import annotations

from typing import Mapping, Sequence

import torch

from sparsevis.schema import EnvConfig, TransformsConfig, checked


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
