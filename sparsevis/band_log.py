"""Training-log columns of success per obstacle-height band (not in the paper).

The success rate of the episodes that ended in a batch, split by terrain (steps, stairs)
and by the episode's obstacle height (``("task", "obstacle_height")``: riser or step height)
in the 3 cm bands of ``study=risers`` (conf/study/risers.yaml), so that a training run can be
followed against frames in the bands an evaluation reports.  Independent of terrain levels:
the bands are the same whatever draws the heights.
"""

from __future__ import annotations

import math

import torch

from sparsevis.envs.terrain import TERRAIN_KINDS

#: Height bands (m), as ``study=risers``; the last includes its upper edge.
HEIGHT_BANDS = ((0.02, 0.05), (0.05, 0.08), (0.08, 0.11), (0.11, 0.14), (0.14, 0.17), (0.17, 0.20))
BAND_TERRAINS = ("step", "stairs")


def band_label(low: float, high: float) -> str:
    """``(0.02, 0.05)`` -> ``"2_5cm"``."""
    return f"{round(low * 100)}_{round(high * 100)}cm"


BAND_COLUMNS = tuple(f"success_rate_{kind}_{band_label(lo, hi)}" for kind in BAND_TERRAINS for lo, hi in HEIGHT_BANDS)


def success_by_band(
    terrain: torch.Tensor, height: torch.Tensor, success: torch.Tensor, done: torch.Tensor
) -> dict[str, float]:
    """Success rate of the ended episodes (``done``) per ``BAND_COLUMNS`` column; NaN where
    none ended.  All arguments have one entry per step (same shape): ``terrain`` indices
    into ``TERRAIN_KINDS``, ``height`` (m), ``success`` and ``done`` flags, read on the
    episode's last step."""
    out = {}
    last = len(HEIGHT_BANDS) - 1
    for kind in BAND_TERRAINS:
        ended = done & (terrain == TERRAIN_KINDS.index(kind))
        for b, (lo, hi) in enumerate(HEIGHT_BANDS):
            top = height <= hi + 1e-6 if b == last else height < hi
            sel = ended & (height >= lo) & top
            out[f"success_rate_{kind}_{band_label(lo, hi)}"] = (
                float(success[sel].float().mean()) if sel.any() else math.nan
            )
    return out
