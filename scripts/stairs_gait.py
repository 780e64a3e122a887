"""Why a policy fails high stairs, measured: its feet over each riser edge, its base over the
stairs and the first body that touches the terrain, per riser band (issue 27, item 1).

    python scripts/stairs_gait.py anymal_b_delta --out runs/gait/delta --repetitions 30

Runs the paper's stairs at 0.6 m/s (``conf/scenario/stairs_v06.yaml``) for each band of
``--bands`` (default 11-14, 14-17, 17-20 cm) and records, for every episode, each foot's
centre and terrain contact, the base's pose and the first contact of a body other than a
foot with the stairs (at or past the first riser's face). Writes per band ``crossings.csv`` (one row per foot and riser edge:
``sparsevis.evaluation.gait.EdgeCrossing``), ``episodes.csv`` (outcome, first contact,
base pitch and height on the stairs) and ``gait.png``; ``summary.csv``, ``feet.csv`` (per foot) and a printed table
compare the bands. The evaluation's own files lie beside them.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import csv
import math
import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import torch  # noqa: E402,F401  - torch/torchrl before dm_control (an EGL import-order crash)
import torchrl  # noqa: E402,F401
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from sparsevis.envs.robot import LEGS  # noqa: E402
from sparsevis.envs.task import LocomotionTask  # noqa: E402
from sparsevis.evaluation.gait import edge_crossings, stair_edges  # noqa: E402

BANDS = ((0.11, 0.14), (0.14, 0.17), (0.17, 0.20))
TREAD, N_STEPS = 0.30, 4  # the paper's stairs (conf/terrain/paper.yaml)
CONTACT_DIST = 2e-3  # m: a contact within this distance touches


class Track:
    """One task's first episode, step by step."""

    def __init__(self, task):
        self.episode = task._ep
        self.riser = float(task.terrain.params["riser"])
        self.start_x, self.goal_x = float(task.terrain.start_x), float(task.goal_x)
        self.radius = float(task.foot_radius)
        self.terrain = task.terrain
        self.base, self.pitch, self.feet, self.contact = [], [], [], []
        # (body, step, x past the first edge, z) of the first contact with the stairs of a body
        # other than a foot, and of a body of the fall test (base, hips, thighs)
        self.first_contact = self.first_fatal = None
        self.outcome, self.fall_causes = None, ""

    def record(self, task, state) -> None:
        m, d = task.mj_model, task.mj_data
        base = np.asarray(state["base_pos"], float)
        rot = np.asarray(task.ray_pose()[1]).reshape(3, 3)
        self.base.append(base)
        self.pitch.append(math.degrees(math.asin(float(np.clip(rot[2, 0], -1.0, 1.0)))))
        self.feet.append(np.array(task.foot_positions(), float))
        feet_ids, terrain = task._contacts.foot_ids, task._contacts.is_terrain
        touching = np.zeros(len(feet_ids), bool)
        for i in range(d.ncon):
            c = d.contact[i]
            if c.dist > CONTACT_DIST or not (terrain[c.geom1] or terrain[c.geom2]):
                continue
            other = c.geom2 if terrain[c.geom1] else c.geom1
            slot = np.flatnonzero(feet_ids == other)
            if len(slot):
                touching[slot[0]] = True
            elif not terrain[other] and c.pos[0] >= self.start_x - CONTACT_DIST:
                name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[other]) or "?"
                where = (name.split("/")[-1], len(self.base) - 1, float(c.pos[0]) - self.start_x, float(c.pos[2]))
                if self.first_contact is None:
                    self.first_contact = where
                if self.first_fatal is None and task._contacts.fatal_pair[c.geom1, c.geom2]:
                    self.first_fatal = where
        self.contact.append(touching)
        if state["fallen"]:
            self.outcome, self.fall_causes = "fall", " ".join(task.fall_causes())
        elif base[0] >= self.goal_x:
            self.outcome = "goal"

    def arrays(self):
        return np.array(self.base), np.array(self.pitch), np.array(self.feet), np.array(self.contact)


@contextlib.contextmanager
def recording(tracks: dict):
    """Every task's first episode, recorded at each ``record_step`` until it ends."""
    original = LocomotionTask.record_step

    def record_step(self, state):
        original(self, state)
        track = tracks.get(id(self))
        if track is None:
            track = tracks[id(self)] = Track(self)
        if track.episode is self._ep and track.outcome is None:
            track.record(self, state)

    LocomotionTask.record_step = record_step
    try:
        yield tracks
    finally:
        LocomotionTask.record_step = original


def episode_rows(tracks) -> tuple[list[dict], list[dict]]:
    """(crossings, episodes) rows of the recorded tracks."""
    crossings, episodes = [], []
    for e, t in enumerate(tracks):
        base, pitch, feet, contact = t.arrays()
        edges_x, tops_z = stair_edges(t.start_x, t.riser, TREAD, N_STEPS)
        outcome = t.outcome or "time_limit"
        for f, leg in enumerate(LEGS):
            for c in edge_crossings(feet[:, f, 0], feet[:, f, 2], contact[:, f], edges_x, tops_z, t.radius):
                crossings.append({"episode": e, "outcome": outcome, "riser_m": t.riser, "foot": leg, **vars(c)})
        on_stairs = (base[:, 0] >= t.start_x) & (base[:, 0] <= edges_x[-1] + TREAD)
        ground = t.terrain.height_at(base[:, 0], base[:, 1])
        episodes.append(
            {
                "episode": e,
                "outcome": outcome,
                "riser_m": t.riser,
                "fall_causes": t.fall_causes,
                **contact_columns("first_contact", t.first_contact, t, base, pitch),
                **contact_columns("first_fatal", t.first_fatal, t, base, pitch),
                "max_base_x_past_first_edge_m": float(base[:, 0].max()) - t.start_x,
                "pitch_on_stairs_deg": float(np.median(pitch[on_stairs])) if on_stairs.any() else math.nan,
                "height_on_stairs_m": float(np.median((base[:, 2] - ground)[on_stairs]))
                if on_stairs.any()
                else math.nan,
            }
        )
    return crossings, episodes


def contact_columns(prefix: str, contact, t: Track, base, pitch) -> dict:
    """Where a recorded contact lies on the stairs: its body, riser (1-based), x past that
    riser's edge, depth below its top, and the base's x, height and pitch at that step."""
    keys = ("", "_riser", "_x_past_edge_m", "_z_below_top_m", "_base_x_m", "_base_height_m", "_pitch_deg")
    if contact is None:
        return {prefix + k: "" for k in keys}
    body, step, x_past, z = contact
    k = int(math.floor(x_past / TREAD)) + 1
    ground = float(t.terrain.height_at(base[step, 0], base[step, 1]))
    values = (
        body,
        k,
        x_past - TREAD * (k - 1),
        k * t.riser - z,
        base[step, 0] - t.start_x,
        base[step, 2] - ground,
        pitch[step],
    )
    return {prefix + key: value for key, value in zip(keys, values)}


def write_csv(path: Path, rows: list[dict]) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]) if rows else ["empty"])
        writer.writeheader()
        writer.writerows(rows)


def median(rows, key, **where) -> float:
    values = [r[key] for r in rows if all(r[k] in v for k, v in where.items()) and not math.isnan(r[key])]
    return float(np.median(values)) if values else math.nan


def summary(band: str, crossings: list[dict], episodes: list[dict]) -> dict:
    fore, hind = {"foot": ("LF", "RF")}, {"foot": ("LH", "RH")}
    first = collections.Counter(e["first_fatal"] for e in episodes if e["first_fatal"])
    fore_rows = [c for c in crossings if c["foot"] in ("LF", "RF")]
    return {
        "band": band,
        "episodes": len(episodes),
        "success": sum(e["outcome"] == "goal" for e in episodes) / max(len(episodes), 1),
        "fore_clearance_m": median(crossings, "clearance", **fore),
        "fore_stubs": sum(c["clearance"] < 0 for c in fore_rows) / max(len(fore_rows), 1),
        "hind_clearance_m": median(crossings, "clearance", **hind),
        "fore_liftoff_distance_m": median(crossings, "liftoff_distance", **fore),
        "fore_swing_height_m": median(crossings, "swing_height", **fore),
        "fore_step_length_m": median(crossings, "step_length", **fore),
        "pitch_on_stairs_deg": median(episodes, "pitch_on_stairs_deg"),
        "height_on_stairs_m": median(episodes, "height_on_stairs_m"),
        "first_fall_test_contacts": " ".join(f"{b}:{n}" for b, n in first.most_common()),
    }


def per_foot(band: str, crossings: list[dict]) -> list[dict]:
    """One row per foot: its riser-edge crossings, median clearance over the edge, the share it
    stubs (clearance below 0), median liftoff distance and swing height."""
    rows = []
    for foot in ("LF", "RF", "LH", "RH"):
        mine = [c for c in crossings if c["foot"] == foot]
        rows.append(
            {
                "band": band,
                "foot": foot,
                "crossings": len(mine),
                "clearance_m": median(mine, "clearance"),
                "stubs": sum(c["clearance"] < 0 for c in mine) / max(len(mine), 1),
                "liftoff_distance_m": median(mine, "liftoff_distance"),
                "swing_height_m": median(mine, "swing_height"),
            }
        )
    return rows


def plot(path: Path, band: str, crossings: list[dict], episodes: list[dict], tracks) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colour = {"goal": "tab:green", "fall": "tab:red", "time_limit": "tab:orange"}
    fig, ax = plt.subplots(2, 2, figsize=(11, 8))
    for c in crossings:
        dx = {"LF": -0.15, "RF": -0.05, "LH": 0.05, "RH": 0.15}[c["foot"]]
        marker = "o" if c["foot"] in ("LF", "RF") else "^"
        ax[0, 0].scatter(c["edge"] + dx, c["clearance"], s=12, c=colour[c["outcome"]], marker=marker)
    ax[0, 0].axhline(0.0, color="k", lw=0.8)
    ax[0, 0].set(xlabel="riser edge (o fore LF/RF, ^ hind LH/RH)", ylabel="foot clearance over the edge [m]")
    for c in crossings:
        if c["foot"] in ("LF", "RF"):
            ax[0, 1].scatter(
                c["liftoff_distance"], c["swing_height"], s=12, c="tab:red" if c["clearance"] < 0 else "tab:blue"
            )
    ax[0, 1].set(xlabel="fore foot's liftoff distance to the riser [m]", ylabel="swing height [m] (red: stub)")
    for t in tracks:
        base, pitch, *_ = t.arrays()
        ax[1, 0].plot(base[:, 0] - t.start_x, pitch, c=colour[t.outcome or "time_limit"], lw=0.7)
    for k in range(N_STEPS):
        ax[1, 0].axvline(k * TREAD, color="grey", lw=0.5)
    ax[1, 0].set(xlabel="base x past the first riser edge [m]", ylabel="base pitch, nose up [deg]", xlim=(-1.0, 2.5))
    for e in episodes:
        if e["first_fatal"]:
            xy = (e["first_fatal_base_x_m"], e["first_fatal_z_below_top_m"])
            ax[1, 1].scatter(*xy, s=14, c=colour[e["outcome"]])
            ax[1, 1].annotate(f"{e['first_fatal']} r{e['first_fatal_riser']}", xy, fontsize=6)
    ax[1, 1].set(
        xlabel="base x past the first edge at the contact [m]",
        ylabel="contact depth below the riser's top [m]",
        title="first contact of a body of the fall test (base, hips, thighs)",
    )
    fig.suptitle(f"{band}: green goal, red fall, orange time limit")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_band(checkpoint: str, lo: float, hi: float, repetitions: int, out: Path):
    from sparsevis.evaluation.plan import compose_evaluate
    from sparsevis.evaluation.runner import evaluate

    overrides = [
        f"checkpoint={checkpoint}",
        "scenario=stairs_v06",
        f"repetitions={repetitions}",
        f"scenario.terrain_params.riser=[{lo},{hi}]",
        "plots=false",
        "save_trajectories=false",
        f"out={out}",
    ]
    cfg, choices = compose_evaluate(overrides)
    with recording({}) as tracks:
        evaluate(cfg, choices, overrides=overrides, log=lambda *a: None)
    return list(tracks.values())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("checkpoint", help="policy file, run directory or shipped policy name")
    parser.add_argument("--out", required=True, help="new directory (refused where it exists)")
    parser.add_argument("--repetitions", type=int, default=30)
    parser.add_argument("--bands", nargs="+", default=[f"{lo}-{hi}" for lo, hi in BANDS], metavar="LOW-HIGH")
    args = parser.parse_args()
    bands = []
    for text in args.bands:
        try:
            lo, hi = (float(v) for v in text.split("-"))
        except ValueError:
            parser.error(f"--bands {text!r}: give LOW-HIGH riser heights in metres, e.g. 0.14-0.17")
        if not 0 < lo < hi:
            parser.error(f"--bands {text!r}: need 0 < LOW < HIGH")
        bands.append((lo, hi))
    out = Path(args.out)
    if out.exists():
        parser.error(f"--out {str(out)!r} exists; choose a new directory")
    rows, feet = [], []
    for lo, hi in bands:
        band = f"{round(lo * 100)}-{round(hi * 100)} cm"
        band_dir = out / f"riser_{round(lo * 100)}_{round(hi * 100)}cm"
        tracks = run_band(args.checkpoint, lo, hi, args.repetitions, band_dir)
        crossings, episodes = episode_rows(tracks)
        write_csv(band_dir / "crossings.csv", crossings)
        write_csv(band_dir / "episodes.csv", episodes)
        plot(band_dir / "gait.png", band, crossings, episodes, tracks)
        rows.append(summary(band, crossings, episodes))
        feet += per_foot(band, crossings)
        print({k: round(v, 3) if isinstance(v, float) else v for k, v in rows[-1].items()}, flush=True)
    write_csv(out / "summary.csv", rows)
    write_csv(out / "feet.csv", feet)


if __name__ == "__main__":
    main()
