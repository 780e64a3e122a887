"""The training log: falls split by terrain, and logs from before a column existed."""

import csv
import os
import math

import torch
from tensordict import TensorDict

from sparsevis.band_log import BAND_COLUMNS
from sparsevis.envs.task import REWARD_TERM_NAMES
from sparsevis.envs.terrain import TERRAIN_KINDS
from sparsevis.training.statistics import batch_statistics
from sparsevis.training.train_log import LOG_COLUMNS, CSVLog, truncate_log


def _batch(terrain: list[int], terminated: list[bool], *, done=None, success=None, height=None) -> TensorDict:
    """One sub-environment's collected steps (batch [T]) with the keys the log reads."""
    n = len(terrain)
    z = torch.zeros(n, 1)
    term = torch.tensor(terminated).reshape(n, 1)
    done = term.clone() if done is None else torch.tensor(done).reshape(n, 1)
    success = torch.zeros(n, 1, dtype=torch.bool) if success is None else torch.tensor(success).reshape(n, 1)
    height = torch.full((n, 1), math.nan) if height is None else torch.tensor(height).reshape(n, 1)
    reward_terms = TensorDict({k: z.clone() for k in REWARD_TERM_NAMES}, [n])
    kind = torch.tensor(terrain).reshape(n, 1)
    nxt = TensorDict(
        {
            "done": done,
            "terminated": term,
            "success": success,
            "episode_return": z.clone(),
            "step_count": torch.ones(n, 1, dtype=torch.int64),
            "reward_terms": reward_terms,
            "task": TensorDict({"terrain": kind, "obstacle_height": height}, [n]),
        },
        [n],
    )
    task = TensorDict({"terrain": kind.clone(), "level": torch.full((n, 1), -1, dtype=torch.int64)}, [n])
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


def test_the_log_reports_success_of_ended_episodes_per_obstacle_and_height_band():
    flat, step, stairs = (TERRAIN_KINDS.index(k) for k in ("flat", "step", "stairs"))
    # stairs: two episodes end in 2-5 cm (one success), one in 17-20 cm (the band's top
    # edge, a failure); a stairs step that did not end counts for nothing; one step episode
    # ends in 11-14 cm with success; a flat episode has no height.
    batch = _batch(
        [stairs] * 5 + [step, flat],
        [False] * 7,
        done=[True, True, False, True, True, True, True],
        success=[True, False, True, False, False, True, True],
        height=[0.03, 0.049, 0.03, 0.20, 0.12, 0.12, math.nan],
    )
    stats = batch_statistics(batch, control_dt=0.01)
    assert stats["success_rate_stairs_2_5cm"] == 0.5
    assert stats["success_rate_stairs_17_20cm"] == 0.0
    assert stats["success_rate_stairs_11_14cm"] == 0.0  # ended (done) and failed
    assert stats["success_rate_step_11_14cm"] == 1.0
    assert math.isnan(stats["success_rate_stairs_5_8cm"]) and math.isnan(stats["success_rate_step_2_5cm"])
    assert set(BAND_COLUMNS) <= set(LOG_COLUMNS) and "reward_collision" in LOG_COLUMNS
    assert stats["reward_collision"] == 0.0
    # the bands are study=risers' bands, so training and evaluation columns line up
    from sparsevis.config import compose, to_container

    study = to_container(compose("evaluate", ["study=risers"]))["study"]
    bands = ["{}_{}cm".format(*(round(100 * v) for v in p["riser"])) for p in study["grid"]["terrain_params"]]
    assert [c.removeprefix("success_rate_stairs_") for c in BAND_COLUMNS if "stairs" in c] == bands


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
    assert rows[1]["falls_per_1k_steps_stairs"] == "3"  # rewritten compact (LOG_DIGITS)
    truncate_log(path, 1)  # resuming from iteration 1 drops the later row, header kept
    with open(path, newline="") as f:
        assert [r["iteration"] for r in csv.DictReader(f)] == ["1"]


def test_a_logged_float_keeps_six_significant_digits_and_an_older_log_is_compacted(tmp_path):
    path = tmp_path / "train_log.csv"
    log = CSVLog(path)
    log.write(
        {"iteration": 1, "frames": 10000, "stage": "delta", "wall_time_s": 24477.82228255272, "fps": float("nan")}
    )
    log.close()
    (row,) = csv.DictReader(open(path))
    assert (row["iteration"], row["frames"], row["stage"]) == ("1", "10000", "delta")
    assert row["wall_time_s"] == "24477.8" and row["fps"] == "nan"
    # a log of 17-digit floats (before LOG_DIGITS): rewritten compact when a resume truncates it
    rows = [{"iteration": i, "value_loss": 4.366606965661049, "learning_rate": 2.0000000949949026e-05} for i in (1, 2)]
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=LOG_COLUMNS)
        writer.writeheader()
        writer.writerows({k: r.get(k, "") for k in LOG_COLUMNS} for r in rows)
    truncate_log(path, 1)
    (row,) = csv.DictReader(open(path))
    assert row["value_loss"] == "4.36661" and row["learning_rate"] == "2e-05" and row["iteration"] == "1"


def _iterations_in(path) -> list[str]:
    with open(path, newline="") as f:
        return [r["iteration"] for r in csv.DictReader(f)]


def test_a_log_replaced_under_a_running_training_gets_its_rows_back(tmp_path, capsys):
    """Before: ``git stash`` of a tracked run while it trained replaced train_log.csv; the run
    went on appending to the deleted file (165 rows of the stairs line, recovered by hand
    from /proc). Now the next write puts the whole log back and keeps the other file aside."""
    path = tmp_path / "train_log.csv"
    log = CSVLog(path)
    for i in (1, 2):
        log.write({"iteration": i, "frames": 10 * i})
    foreign = tmp_path / "checked_out.csv"
    foreign.write_text("iteration,frames\n1,10\n")  # what git writes: a new file, renamed over it
    os.replace(foreign, path)
    assert capsys.readouterr().err == ""
    log.write({"iteration": 3, "frames": 30})
    assert _iterations_in(path) == ["1", "2", "3"]
    assert (tmp_path / "train_log.csv.replaced-1").read_text() == "iteration,frames\n1,10\n"
    assert "was deleted or replaced while the run wrote it" in capsys.readouterr().err
    path.unlink()  # deleted: back again, nothing to keep aside
    log.write({"iteration": 4, "frames": 40})
    log.write({"iteration": 5, "frames": 50})
    log.close()
    assert _iterations_in(path) == ["1", "2", "3", "4", "5"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["train_log.csv", "train_log.csv.replaced-1"]
