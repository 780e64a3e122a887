"""Every private (underscore) torchrl name the package uses, imported here and only here.

torchrl may move or change these without notice: a torchrl upgrade that breaks one breaks
this import first, and what to re-check is listed in one place. Checked against torchrl
0.14.1 (the version ``pyproject.toml`` pins).

Not imports, so not here: the ``Transform`` / ``EnvBase`` hooks the package overrides
(``_apply_transform``, ``_call``, ``_reset``, ``_step``, ``_set_seed``), which torchrl
documents as the way to write a transform or an env; and one undocumented hook,
``Transform._reset_on_native_autoreset`` (torchrl 0.14.1 calls it after an env-side
auto-reset), which ``RayAblation`` overrides (``transforms/ablation.py``). Public names are
imported from torchrl's public namespaces (``torchrl.data``, ``torchrl.envs``), not from the
modules that define them.
"""

from __future__ import annotations

# Decorator of a transform's ``transform_observation_spec`` (and the like): on a ``Composite``
# spec it calls the function on the spec of each in_key and stores the result under the
# matching out_key; on a leaf spec it calls the function on it. torchrl's own
# ``ClipTransform`` and ``ObservationTransform``s use it. (torchrl 0.14.1,
# ``torchrl/envs/transforms/_base.py``.)
from torchrl.envs.transforms._base import _apply_to_composite

# Context manager ``_set_missing_tolerance(transform, mode)``: while in it,
# ``transform.missing_tolerance`` is ``mode`` (restored on exit), so that a custom ``_reset``
# can call ``_call`` on a reset tensordict without the keys only a step writes. torchrl's
# docstring recommends it for exactly that. (torchrl 0.14.1,
# ``torchrl/envs/transforms/utils.py``.)
from torchrl.envs.transforms.utils import _set_missing_tolerance

__all__ = ["_apply_to_composite", "_set_missing_tolerance", "set_ray_weight_sync_timeout"]


def set_ray_weight_sync_timeout(seconds: float) -> None:
    """How long the learner waits for every Ray worker to join the weight sync: torchrl's
    module constant ``_DIST_TIMEOUT`` (60 s), read when its ``TCPStore`` is made. A worker that
    imports torch and builds its envs on a busy core can take longer (the Ray tests timed out
    at 60 s beside two trainings on two cores). (torchrl 0.14.1,
    ``torchrl/weight_update/_ray.py``.)"""
    from datetime import timedelta

    from torchrl.weight_update import _ray

    _ray._DIST_TIMEOUT = timedelta(seconds=seconds)
