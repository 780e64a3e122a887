"""Where a policy's stairs falls happen: for every fall of a stairs evaluation, the body of the
fall test that touches the terrain, the riser it touches (1-based) and how far past that riser's
edge, with the pose at that instant (base height above the ground under it, pitch). The
evaluation's ``fall_cause`` names the body; this says which riser and in what posture, e.g.
"the fore hip meets riser 2's edge while the base is still in front of riser 1".

    python scripts/fall_geometry.py results/training/X/checkpoints/frames_0008000000.pt \\
        --riser 0.17 0.20 --repetitions 20 --out runs/fall_geometry/X_17_20

Writes ``falls.csv`` (one row per fall; the evaluation's own files beside it) and prints the
first contact's (body, riser) counts and the median pose. The paper's course: stairs at
0.6 m/s, treads 0.30 m, first riser 1-2 m ahead (``conf/scenario/stairs_v06.yaml``).
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import csv
import math
import os
import statistics

os.environ.setdefault("MUJOCO_GL", "egl")

import torch  # noqa: E402,F401  - torch/torchrl before dm_control (an EGL import-order crash)
import torchrl  # noqa: E402,F401
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from sparsevis.envs import task_readout  # noqa: E402

FIELDS = ["fall", "causes", "riser_m", "base_x_past_riser1_m", "base_height_m", "pitch_up_deg"]
FIELDS += ["body", "riser", "x_past_edge_m", "z_m", "z_below_riser_top_m"]


def fall_row(task) -> dict:
    """The fallen state of ``task`` (a ``LocomotionTask`` on stairs) as one ``falls.csv`` row."""
    m, d, ep = task.mj_model, task.mj_data, task._ep
    terrain = ep.terrain
    riser, tread = terrain.params.get("riser", math.nan), terrain.params.get("tread", 0.30)
    q0 = task.layout.qpos_adr
    base = np.array(d.qpos[q0 : q0 + 3])
    rot = np.asarray(task.ray_pose()[1]).reshape(3, 3)
    row = {
        "riser_m": riser,
        "base_x_past_riser1_m": base[0] - terrain.start_x,
        "base_height_m": base[2] - float(terrain.height_at(base[0], base[1])),
        "pitch_up_deg": math.degrees(math.asin(float(np.clip(rot[2, 0], -1.0, 1.0)))),  # body x's world z
    }
    fatal = set(task._contacts.fatal_bodies_touching(m, d))
    for i in range(d.ncon):  # the first contact of a body of the fall test
        c = d.contact[i]
        names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g]) or "" for g in (c.geom1, c.geom2)]
        body = next((n.split("/")[-1] for n in names if n.split("/")[-1] in fatal), None)
        if body is None:
            continue
        x_rel = float(c.pos[0]) - terrain.start_x
        k = int(math.floor(x_rel / tread)) + 1
        row.update(
            body=body,
            riser=k,
            x_past_edge_m=x_rel - (k - 1) * tread,
            z_m=float(c.pos[2]),
            z_below_riser_top_m=k * riser - float(c.pos[2]),
        )
        break
    return row


@contextlib.contextmanager
def recording_falls(rows: list):
    """Every ``fall_causes()`` the rollout asks for (once per fall, the physics still fallen)
    also appends ``fall_row`` of that task to ``rows``."""
    original = task_readout.TaskReadout.fall_causes

    def fall_causes(self):
        causes = original(self)
        rows.append({"fall": len(rows), "causes": " ".join(causes), **fall_row(self)})
        return causes

    task_readout.TaskReadout.fall_causes = fall_causes
    try:
        yield rows
    finally:
        task_readout.TaskReadout.fall_causes = original


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("checkpoint", help="policy file, run directory or shipped policy name")
    parser.add_argument("--riser", nargs=2, type=float, default=[0.10, 0.20], metavar=("LOW", "HIGH"))
    parser.add_argument("--repetitions", type=int, default=20)
    parser.add_argument("--out", required=True, help="new directory (refused if it holds a result)")
    args = parser.parse_args()
    from sparsevis.evaluation.plan import compose_evaluate
    from sparsevis.evaluation.runner import evaluate

    lo, hi = args.riser
    overrides = [
        f"checkpoint={args.checkpoint}",
        "scenario=stairs_v06",
        f"repetitions={args.repetitions}",
        f"scenario.terrain_params.riser=[{lo},{hi}]",
        "plots=false",
        "save_trajectories=false",
        f"out={args.out}",
    ]
    cfg, choices = compose_evaluate(overrides)
    with recording_falls([]) as rows:
        evaluate(cfg, choices, overrides=overrides, log=print)
    with open(os.path.join(args.out, "falls.csv"), "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=FIELDS)
        writer.writeheader()
        writer.writerows(rows)
    first = collections.Counter((r.get("body"), r.get("riser")) for r in rows)
    print(f"{len(rows)} falls; first contact (body, riser): {first.most_common()}")
    for key in ("base_x_past_riser1_m", "base_height_m", "pitch_up_deg"):
        if rows:
            print(f"  median {key}: {statistics.median(r[key] for r in rows):+.3f}")


if __name__ == "__main__":
    main()
