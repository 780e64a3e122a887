"""torchrl's loggers for real: TensorBoard event files hold the scalars of train_log.csv
(tensorboard's own reader), and W&B runs offline into the run directory."""

from __future__ import annotations

import json
import math

import pytest

from _train_util import FRAMES_PER_ITER, read_log, tiny_cfg
from _extras import need

NOT_SCALARS = ("iteration", "stage")  # the x axis is frames; the stage is a string


def csv_scalars(run_dir) -> tuple[list[str], dict[str, list[tuple[int, float]]]]:
    header, rows = read_log(run_dir)
    # a column empty in every row (approx_kl without algo.desired_kl) has no scalar to log
    names = [c for c in header if c not in NOT_SCALARS and any(r[c] != "" for r in rows)]
    return names, {n: [(int(r["frames"]), float(r[n])) for r in rows if r[n] != ""] for n in names}


def same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == pytest.approx(
        b, rel=5e-6, abs=1e-6
    )  # the CSV keeps 6 significant digits


def test_tensorboard_event_files_hold_the_scalars_of_the_csv(tmp_path):
    need("tensorboard")
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    from sparsevis.training.loop import train

    run_dir = tmp_path / "run"
    train(tiny_cfg("logger.backend=tensorboard", f"total_frames={2 * FRAMES_PER_ITER}"), run_dir)
    events = sorted((run_dir / "logs").rglob("events.out.tfevents.*"))
    assert events, f"no event file below {run_dir / 'logs'}"
    acc = EventAccumulator(str(events[0].parent), size_guidance={"scalars": 0})
    acc.Reload()
    names, scalars = csv_scalars(run_dir)
    assert set(acc.Tags()["scalars"]) == set(names)
    for name in names:
        logged = [(e.step, e.value) for e in acc.Scalars(name)]
        assert [s for s, _ in logged] == [s for s, _ in scalars[name]] == [16, 32], name
        assert all(same(a, b) for (_, a), (_, b) in zip(logged, scalars[name])), name


def test_wandb_offline_writes_the_run_into_the_run_directory(tmp_path, monkeypatch):
    need("wandb")
    from sparsevis.training.loop import train

    monkeypatch.setenv("WANDB_SILENT", "true")
    monkeypatch.delenv("WANDB_MODE", raising=False)
    run_dir = tmp_path / "run"
    train(tiny_cfg("logger.backend=wandb", "logger.offline=true", f"total_frames={2 * FRAMES_PER_ITER}"), run_dir)
    wandb = need("wandb")
    wandb.teardown()  # run.finish() returns before wandb-core's writer has flushed the log
    runs = sorted((run_dir / "logs").rglob("offline-run-*"))
    assert len(runs) == 1, f"expected one offline run below {run_dir / 'logs'}: {runs}"
    (log,) = runs[0].glob("run-*.wandb")  # what `wandb sync` uploads later
    data = log.read_bytes()
    assert data.startswith(b":W&B"), "not a W&B transaction log"
    names, scalars = csv_scalars(run_dir)
    for name in names:
        values = [v for _, v in scalars[name]]
        logged = logged_values(data, name)
        assert logged, f"{name} is not in the W&B run"
        assert all(any(same(a, b) for b in values) for a in logged), (name, logged, values)
        assert all(any(same(a, b) for a in logged) for b in values), (name, logged, values)


def logged_values(data: bytes, name: str) -> list[float]:
    """The values logged under ``name`` in a W&B transaction log: each history/summary item
    is ``nested_key`` (field 2: 0x12, length, name) then ``value_json`` (field 16: 0x82 0x01,
    length, JSON). wandb 0.31 has no Python reader of this log (it moved into wandb-core);
    the test's log is a few kB, so no record is split across the log's 32 kB blocks."""
    key = b"\x12" + bytes([len(name)]) + name.encode() + b"\x82\x01"
    out, pos = [], 0
    while (pos := data.find(key, pos)) != -1:
        pos += len(key)
        out.append(float(json.loads(data[pos + 1 : pos + 1 + data[pos]])))
    return out
