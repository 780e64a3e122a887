"""Mirror symmetry in the PPO update (``algo.symmetry``; rsl_rl's ``symmetry_cfg``, not the paper's).

``augment``: each minibatch is extended with its mirrored copy (``envs/mirror.py``: the
observations the actor and critic read and the actions mirrored; advantages, value targets
and the old log-probabilities shared), as rsl_rl's ``use_data_augmentation`` does.
``augment_and_loss`` adds rsl_rl's mirror loss, ``symmetry_coeff`` times the mean squared
difference between the actor's mean on the mirrored observations and the mirror of its mean
on the originals (the latter detached).
"""

from __future__ import annotations

from typing import Sequence

import torch
from tensordict import TensorDict

from sparsevis.envs.mirror import ACTION, MirrorMap, observation_mirrors
from sparsevis.schema.algo import SYMMETRY_MODES, PPOConfig


class Symmetry:
    """The mirror of a minibatch and the mirror loss for the observation keys ``obs_keys``.

    Args:
        obs_keys: every observation key the actor or the critic reads.
        n_rays: the ray fan's size.
        mode: one of :data:`SYMMETRY_MODES` other than ``none``.
        coeff: the mirror loss's coefficient (``augment_and_loss``).
    """

    def __init__(self, obs_keys: Sequence[str], n_rays: int, mode: str, coeff: float):
        if mode not in SYMMETRY_MODES[1:]:
            raise ValueError(f"algo.symmetry={mode!r}; allowed here: {', '.join(SYMMETRY_MODES[1:])}")
        known = observation_mirrors(n_rays)
        missing = [k for k in obs_keys if k not in known]
        if missing:
            raise ValueError(f"algo.symmetry={mode}: no mirror for observation keys {missing}; known: {sorted(known)}")
        self.maps: dict[str, MirrorMap] = {k: known[k] for k in obs_keys}
        self.with_loss = mode == "augment_and_loss"
        self.coeff = float(coeff)

    def mirrored(self, mb: TensorDict) -> TensorDict:
        """``mb`` with its observations and actions mirrored, every other entry shared."""
        out = mb.clone(False)
        for key, mirror in self.maps.items():
            out.set(key, mirror(mb.get(key)))
        out.set("action", ACTION(mb.get("action")))
        return out

    def augmented(self, mb: TensorDict) -> TensorDict:
        """The minibatch followed by its mirror (twice its size)."""
        return torch.cat([mb, self.mirrored(mb)], dim=0)

    def loss(self, actor, augmented: TensorDict) -> torch.Tensor:
        """The mirror loss of an :meth:`augmented` minibatch (0 without ``augment_and_loss``)."""
        if not self.with_loss:
            return torch.zeros(())
        n = augmented.shape[0] // 2
        mean = actor.get_dist(augmented.select(*self.maps).clone(False)).base_dist.loc
        target = ACTION(mean[:n]).detach()
        return self.coeff * torch.mean((mean[n:] - target) ** 2)


def make_symmetry(algo: PPOConfig, obs_keys: Sequence[str], n_rays: int) -> Symmetry | None:
    """The run's :class:`Symmetry`, or None for ``algo.symmetry=none`` (the paper's)."""
    if algo.symmetry == "none":
        return None
    return Symmetry(obs_keys, n_rays, algo.symmetry, algo.symmetry_coeff)
