"""The training log: falls split by terrain, and logs from before a column existed."""

import csv
import math

import torch
from tensordict import TensorDict

from sparsevis.envs.terrain import TERRAIN_KINDS
from sparsevis.train import LOG_COLUMNS, CSVLog, batch_statistics, truncate_log


def _batch(terrain: list[int], terminated: list[bool]) -> TensorDict:
    """One sub-environment's collected steps (batch [T]) with the keys the log reads."""
    n = len(terrain)
    z = torch.zeros(n, 1)
    term = torch.tensor(terminated).reshape(n, 1)
    reward_terms = TensorDict({k: z.clone() for k in ("torque", "joint_velocity", "orientation",
                                                      "velocity", "heading")}, [n])
    nxt = TensorDict({"done": term.clone(), "terminated": term, "success": torch.zeros(n, 1, dtype=torch.bool),
                      "episode_return": z.clone(), "step_count": torch.ones(n, 1, dtype=torch.int64),
                      "reward_terms": reward_terms}, [n])
    task = TensorDict({"terrain": torch.tensor(terrain).reshape(n, 1),
                       "level": torch.full((n, 1), -1, dtype=torch.int64)}, [n])
    return TensorDict({"task": task, "next": nxt}, [n])


def test_falls_are_counted_per_terrain_per_1k_steps_on_that_terrain():
    flat, stairs = TERRAIN_KINDS.index("flat"), TERRAIN_KINDS.index("stairs")
    # 6 flat steps without a fall, 4 stairs steps with 2 falls (a fall ends its episode).
    batch = _batch([flat] * 6 + [stairs] * 4, [False] * 6 + [False, True, False, True])
    stats = batch_statistics(batch, control_dt=0.01)
    assert stats["falls_per_1k_steps"] == 1000.0 * 2 / 10
    assert stats["falls_per_1k_steps_flat"] == 0.0
    assert stats["falls_per_1k_steps_stairs"] == 1000.0 * 2 / 4
    # no step was spent on step or ramp: no number, rather than a misleading 0
    assert math.isnan(stats["falls_per_1k_steps_step"]) and math.isnan(stats["falls_per_1k_steps_ramp"])
    assert {f"falls_per_1k_steps_{k}" for k in ("flat", "step", "ramp", "stairs")} <= set(LOG_COLUMNS)
    assert math.isnan(stats["terrain_level_stairs"])  # no terrain levels: no level to report


def test_the_log_reports_the_mean_terrain_level_of_the_steps_on_each_obstacle():
    flat, stairs = TERRAIN_KINDS.index("flat"), TERRAIN_KINDS.index("stairs")
    batch = _batch([flat] * 2 + [stairs] * 4, [False] * 6)
    batch["task", "level"] = torch.tensor([-1, -1, 1, 1, 2, 4]).reshape(6, 1)
    stats = batch_statistics(batch, control_dt=0.01)
    assert stats["terrain_level_stairs"] == (1 + 1 + 2 + 4) / 4
    assert math.isnan(stats["terrain_level_step"])


def test_a_log_from_before_the_terrain_columns_is_upgraded_when_a_run_resumes(tmp_path):
    old_columns = [c for c in LOG_COLUMNS if not c.startswith("falls_per_1k_steps_")]
    path = tmp_path / "train_log.csv"
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=old_columns)
        w.writeheader()
        w.writerow({c: (1 if c == "iteration" else 0.5) for c in old_columns})
    log = CSVLog(path)
    log.write({"iteration": 2, "frames": 20, "falls_per_1k_steps_stairs": 3.0})
    log.close()
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    assert tuple(reader.fieldnames) == LOG_COLUMNS
    assert [r["iteration"] for r in rows] == ["1", "2"]
    assert rows[0]["episode_return"] == "0.5" and rows[0]["falls_per_1k_steps_stairs"] == ""
    assert rows[1]["falls_per_1k_steps_stairs"] == "3.0"
    truncate_log(path, 1)  # resuming from iteration 1 drops the later row, header kept
    with open(path, newline="") as f:
        assert [r["iteration"] for r in csv.DictReader(f)] == ["1"]
