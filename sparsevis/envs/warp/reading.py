"""What a measurement of a ``WarpLocomotionEnv`` reads of its worlds (``Task.reading`` for the
Warp backend): the state views, the episode references, the contact counts of the bodies and
feet that count, the fatal contacts and the lowest terrain under the base and its hips.

``raw_state(env)`` reads the env's device views (``device.py``) and per-world episode state
(``env._st``); ``measure.py`` turns it into the step's quantities.
"""

from __future__ import annotations

import torch

from sparsevis.envs.warp import measure as M
from sparsevis.envs.warp.terrain import surface_height

__all__ = ["raw_state"]


def raw_state(env) -> dict:
    """The raw inputs of ``measure.measure`` and ``measure.fall_test`` for every world of ``env``."""
    v, st = env._v, env._st
    n = env.batch_size[0]
    qpos, qvel = v["qpos"], v["qvel"]
    q0, v0 = env._q0, env._v0
    nacon = v["nacon"][0]
    # live entries of the flat list that the solver sees (ContactType.CONSTRAINT, a bit flag)
    active = (env._con_index < nacon) & ((v["con_type"] & 1) != 0)
    geom, wid = v["con_geom"], v["con_worldid"]
    s = {
        "pos": qpos[:, q0 : q0 + 3],
        "rot": v["xmat"][:, env._base_id],
        "v_world": qvel[:, v0 : v0 + 3],
        "w_body": qvel[:, v0 + 3 : v0 + 6],
        "q": qpos[:, env._joint_qpos],
        "qvel": qvel[:, env._joint_qvel],
        "torque": v["actuator_force"][:, env._act_ids],
        "v_ref": st["v_ref"],
        "yaw_ref": st["yaw_ref"],
        "yaw_lead": st["yaw_lead"],
        "air_time": st["air_time"],
        "last_foot_contact": st["last_foot_contact"],
    }
    if env._any_penalised:
        s["collision_count"] = (
            M.contact_counts(geom, wid, active, env._body_slot, env._is_terrain, n, env._n_bodies)
            .sum(dim=1)
            .to(torch.float32)
        )
    else:
        s["collision_count"] = torch.zeros(n, dtype=torch.float32, device=env.device)
    if env._track_feet:
        s["foot_contact"] = M.contact_counts(geom, wid, active, env._foot_slot, env._is_terrain, n, env._n_feet)
    else:
        s["foot_contact"] = torch.zeros(n, env._n_feet, dtype=torch.bool, device=env.device)
    s["fatal"] = M.fatal_contacts(geom, wid, active, env._fatal_pair, n)
    xy = v["xpos"][:, env._height_bodies, :2]
    s["surface_min"] = surface_height(xy[..., 0], xy[..., 1], st["corners"], st["yc"], st["hy"], st["valid"]).amin(
        dim=1
    )
    return s
