"""A foot's swings and riser-edge crossings on stairs, from its recorded track (pure functions).

A track is one foot's per-step centre ``(x, z)`` and terrain contact; the stairs are their
edges' x and tops' z (riser k, 1-based, rises to ``k * riser`` at ``start_x + (k - 1) *
tread``). A swing runs from a liftoff (the last step in contact) to the next touchdown.
At each edge the foot's *clearance* is its lowest point (centre minus the sphere's radius)
above the edge's top when its centre first passes the edge's x; negative means the foot
meets the riser's face, not its top. ``scripts/stairs_gait.py`` measures these per band.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Swing:
    """Step indices of a liftoff and the next touchdown (``touchdown`` None: still in the air)."""

    liftoff: int
    touchdown: int | None


@dataclass(frozen=True)
class EdgeCrossing:
    """One foot passing one riser edge.

    Args:
        edge: the riser (1-based).
        step: the first step whose foot centre is at or past the edge's x.
        clearance: the foot's lowest point above the edge's top then (m).
        liftoff_distance: the edge's x minus the foot's x at the swing's liftoff (m; nan
            where the foot passed the edge without a swing, e.g. dragged).
        swing_height: the swing's highest foot centre above its liftoff height (m).
        step_length: the swing's touchdown x minus its liftoff x (m; nan: no touchdown).
    """

    edge: int
    step: int
    clearance: float
    liftoff_distance: float
    swing_height: float
    step_length: float


def stair_edges(start_x: float, riser: float, tread: float, n_steps: int) -> tuple[np.ndarray, np.ndarray]:
    """(edge x, top z) of the ``n_steps`` risers going up (``envs/terrain/generators.py``)."""
    k = np.arange(n_steps)
    return start_x + k * tread, (k + 1) * riser


def swings(contact: np.ndarray) -> list[Swing]:
    """Every swing of a per-step contact series (True: on the terrain). A track that starts in
    the air has no liftoff for its first flight, which is not counted."""
    contact = np.asarray(contact, bool)
    out, liftoff = [], None
    for k in range(1, len(contact)):
        if contact[k - 1] and not contact[k]:
            liftoff = k - 1
        elif contact[k] and not contact[k - 1] and liftoff is not None:
            out.append(Swing(liftoff, k))
            liftoff = None
    if liftoff is not None:
        out.append(Swing(liftoff, None))
    return out


def edge_crossings(
    x: np.ndarray, z: np.ndarray, contact: np.ndarray, edges_x: np.ndarray, tops_z: np.ndarray, radius: float
) -> list[EdgeCrossing]:
    """Each edge the track passes (module docstring), in edge order."""
    x, z = np.asarray(x, float), np.asarray(z, float)
    all_swings = swings(contact)
    out = []
    for k, (ex, ez) in enumerate(zip(edges_x, tops_z), start=1):
        past = np.flatnonzero(x >= ex)
        if not len(past):
            break
        step = int(past[0])
        swing = next((s for s in all_swings if s.liftoff < step and (s.touchdown is None or s.touchdown >= step)), None)
        if swing is None:
            lift, height, length = np.nan, np.nan, np.nan
        else:
            end = len(x) if swing.touchdown is None else swing.touchdown + 1
            lift = ex - x[swing.liftoff]
            height = float(z[swing.liftoff : end].max() - z[swing.liftoff])
            length = np.nan if swing.touchdown is None else float(x[swing.touchdown] - x[swing.liftoff])
        out.append(EdgeCrossing(k, step, float(z[step] - radius - ez), float(lift), height, length))
    return out
