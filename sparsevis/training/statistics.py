"""A batch's statistics for the training log: episodes that ended, falls, reward terms,
and falls, terrain levels and success per training terrain and height band."""

from __future__ import annotations

from tensordict import TensorDict

from sparsevis.band_log import success_by_band
from sparsevis.envs.terrain import TERRAIN_KINDS, TRAINING_TERRAINS

REWARD_LOG_TERMS = (
    "torque",
    "joint_velocity",
    "orientation",
    "velocity",
    "heading",
    "collision",
    "feet_air_time",
    "base_height",
    "hip_height",
    "feet_stumble",
    "feet_clearance",
)


def batch_statistics(batch: TensorDict, control_dt: float) -> dict:
    nxt = batch.get("next")
    done = nxt.get("done").squeeze(-1)
    terminated = nxt.get("terminated").squeeze(-1)
    ret = nxt.get("episode_return").squeeze(-1)[done]
    steps = batch.numel()
    stats = {
        "episode_return": float(ret.mean()) if ret.numel() else float("nan"),
        "episode_length": float(nxt.get("step_count").squeeze(-1)[done].float().mean()) if done.any() else float("nan"),
        "falls_per_1k_steps": 1000.0 * float(terminated.sum()) / steps,
        "success_rate": float(nxt.get("success").squeeze(-1)[done].float().mean()) if done.any() else float("nan"),
    }
    for key in REWARD_LOG_TERMS:
        stats[f"reward_{key}"] = float(nxt.get(("reward_terms", key)).mean())
    # Per terrain: falls per 1,000 control steps spent on it, and on an obstacle the mean
    # terrain level (env.terrain_levels) of those steps; NaN where there is nothing to count.
    kind = batch.get(("task", "terrain")).reshape(terminated.shape)
    level = batch.get(("task", "level")).reshape(terminated.shape)
    for name in TRAINING_TERRAINS:
        on = kind == TERRAIN_KINDS.index(name)
        n_on = int(on.sum())
        stats[f"falls_per_1k_steps_{name}"] = 1000.0 * float((terminated & on).sum()) / n_on if n_on else float("nan")
        if name != "flat":
            leveled = on & (level >= 0)
            stats[f"terrain_level_{name}"] = float(level[leveled].float().mean()) if leveled.any() else float("nan")
    # Success of the episodes that ended, per obstacle and height band (on their last step).
    stats.update(
        success_by_band(
            nxt.get(("task", "terrain")).reshape(done.shape),
            nxt.get(("task", "obstacle_height")).reshape(done.shape),
            nxt.get("success").reshape(done.shape),
            done,
        )
    )
    return stats
