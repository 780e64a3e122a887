"""End-to-end evaluation runs with the scripted controller (few, short episodes)."""

from __future__ import annotations

import csv
import json
import os

import imageio.v3 as iio
import matplotlib.image as mpimg
import pytest
import torch

from evaluation_helpers import SMALL
from sparsevis.evaluation import tables
from sparsevis.evaluation.scenarios import EvaluationError

TABLE3 = ["Task", "Success Rate", "v\u0304x [m/s]", "v\u0304y [m/s]", "\u03c8\u0304 [deg]"]
TABLE4 = [
    "Exteroceptive Noise \u03c3n [m]",
    "Success Rate",
    "Ratio v\u0304x [-]",
    "Ratio v\u0304y [-]",
    "Ratio \u03c8\u0304 [-]",
]
TABLE5 = ["Terrain", "Success Rate"]


def _read(path):
    with open(path) as f:
        return f.read()


def _csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_standing_on_flat_ground_table3(evaluate_with):
    result, out = evaluate_with("policy=scripted", "scenario=flat_vx05", *SMALL)
    md = _read(os.path.join(out, "table.md"))
    assert tables.parse_header(md) == TABLE3
    episodes = _csv(os.path.join(out, "scenarios", "flat_vx05", "episodes.csv"))
    assert len(episodes) == 3 and all(e["success"] == "True" and e["end_reason"] == "time_limit" for e in episodes)
    row = result["summaries"]["flat_vx05"]
    # Standing still under a 0.5 m/s command: the forward error is ~0.5 m/s at every step.
    assert row["success_rate"] == 1.0 and row["fall_rate"] == 0.0
    assert row["vx_mean"] == pytest.approx(0.5, abs=0.02)
    assert row["vx_mse"] == pytest.approx(0.25, abs=0.02)
    assert abs(row["vy_mean"]) < 0.02 and abs(row["yaw_mean"]) < 1.0
    # counted: steps k with t = (k + 1) * 0.01 s > 1 s, i.e. all but the first 100 of each episode
    lengths = [round(float(e["time_s"]) / 0.01) for e in episodes]
    assert min(lengths) >= 150 and row["vx_n"] == sum(n - 100 for n in lengths)
    summary = json.loads(_read(os.path.join(out, "summary.json")))
    assert summary["layout"] == "table3" and summary["rows"][0]["scenario"] == "flat_vx05"
    assert "| Flat ground, vx = 0.5, vy = 0 | 100% | 0.25, 0.50 \u00b1 0.00 |" in md


def test_table4_ratios_are_one_for_a_controller_that_ignores_the_rays(evaluate_with):
    result, out = evaluate_with(
        "policy=scripted", "policy.gait=trot", "study=table4", "only=[stairs_v06_noise015]", *SMALL
    )
    md = _read(os.path.join(out, "table.md"))
    assert tables.parse_header(md) == TABLE4
    assert set(result["summaries"]) == {"stairs_v06_noise015", "stairs_v06"}
    row = result["summaries"]["stairs_v06_noise015"]
    for t in ("vx", "vy", "yaw"):
        for k in ("mse", "mean", "std"):
            assert row[f"ratio_{t}_{k}"] == pytest.approx(1.0, rel=1e-6)
    rays = json.loads(_read(os.path.join(out, "summary.json")))["rows"]
    assert {r["scenario"]: r["noise_std"] for r in rays} == {"stairs_v06_noise015": 0.15, "stairs_v06": 0.0}
    assert "| 0.15 | 0% | 1.00, 1.00 \u00b1 1.00 |" in md


def test_table5_layout_and_a_course_that_standing_cannot_pass(evaluate_with):
    result, out = evaluate_with("policy=scripted", "study=table5", "only=[alt_stairs_first_v06_noise003]", *SMALL)
    assert tables.parse_header(_read(os.path.join(out, "table.md"))) == TABLE5
    assert result["summaries"]["alt_stairs_first_v06_noise003"]["success_rate"] == 0.0
    (ep,) = _csv(os.path.join(out, "scenarios", "alt_stairs_first_v06_noise003", "episodes.csv"))[:1]
    assert ep["terrain"] == "alternating_stairs" and float(ep["goal_x"]) > float(ep["start_x"]) > 0


def test_plots_and_video_are_valid_files(evaluate_with):
    result, out = evaluate_with(
        "policy=scripted",
        "policy.gait=trot",
        "scenario=stairs_v06",
        "video=true",
        "repetitions=2",
        "episode_length_s=1.0",
        "video_opts.frame_every=5",
        "plot_opts.width=640",
        "plot_opts.height=480",
        "plot_opts.dpi=80",
    )
    sdir = os.path.join(out, "scenarios", "stairs_v06")
    for png in (
        os.path.join(sdir, "velocities.png"),
        os.path.join(sdir, "joints.png"),
        os.path.join(out, "success.png"),
    ):
        assert mpimg.imread(png).shape[:2] == (480, 640)
    (ep, _) = _csv(os.path.join(sdir, "episodes.csv"))
    steps = round(float(ep["time_s"]) / 0.01)
    frames = (
        iio.imread(os.path.join(sdir, "video.mp4"), plugin="pyav")
        if False
        else iio.imread(os.path.join(sdir, "video.mp4"))
    )
    assert frames.shape == (1 + steps // 5, 240, 320, 3)
    assert frames.std() > 5  # a rendered scene, not a blank frame
    assert "scenarios/stairs_v06/video.mp4" in result["files"]


def test_an_earlier_result_is_not_overwritten(evaluate_with, monkeypatch, tmp_path):
    out = tmp_path / "res"
    evaluate_with(
        "policy=scripted", "scenario=flat_vx05", "repetitions=1", "episode_length_s=0.5", "plots=false", out=out
    )
    before = _read(out / "summary.csv")

    def no_simulation(*a, **k):
        raise AssertionError("simulated although the output must be refused first")

    import sparsevis.evaluation.rollout as rollout

    monkeypatch.setattr(rollout, "run_scenario", no_simulation)
    with pytest.raises(EvaluationError, match="already holds a result.*overwrite=true"):
        evaluate_with("policy=scripted", "scenario=flat_vx05", "repetitions=2", out=out)
    assert _read(out / "summary.csv") == before
    monkeypatch.undo()
    result, _ = evaluate_with(
        "policy=scripted",
        "scenario=flat_vx05",
        "repetitions=2",
        "episode_length_s=0.5",
        "plots=false",
        "overwrite=true",
        out=out,
    )
    assert result["summaries"]["flat_vx05"]["episodes"] == 2
    assert not (out / "scenarios" / "flat_vx05" / "velocities.png").exists()


HOLD = (
    "import sys, time; from sparsevis.run_lock import RunDirLock; "
    "lock = RunDirLock(sys.argv[1]).acquire(); print('held', flush=True); time.sleep(120)"
)


def test_a_second_evaluation_into_a_busy_output_is_refused_naming_the_holder(evaluate_with, monkeypatch, tmp_path):
    """Two evaluations with one out= (overwrite=true included) would clear and interleave each
    other's files; the second stops before any work, naming the first's pid, and goes ahead
    once the first has ended (the OS released its lock, however it ended)."""
    import signal
    import subprocess
    import sys

    out = tmp_path / "busy"
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(out)], stdout=subprocess.PIPE, text=True)
    assert holder.stdout.readline().strip() == "held"
    import sparsevis.evaluation.rollout as rollout

    real = rollout.run_scenario
    monkeypatch.setattr(rollout, "run_scenario", lambda *a, **k: pytest.fail("simulated into a busy output"))
    args = ("policy=scripted", "scenario=flat_vx05", "repetitions=1", "episode_length_s=0.5", "plots=false")
    with pytest.raises(EvaluationError, match=rf"output directory .* is in use by pid {holder.pid} on .*another out="):
        evaluate_with(*args, "overwrite=true", out=out)
    assert sorted(p.name for p in out.iterdir()) == [".lock"]
    holder.send_signal(signal.SIGKILL)
    holder.wait()
    monkeypatch.setattr(rollout, "run_scenario", real)
    result, _ = evaluate_with(*args, out=out)  # the lock file alone is no earlier result
    assert result["summaries"]["flat_vx05"]["episodes"] == 1
    assert ".lock" not in result["files"]


@pytest.fixture
def no_simulation(monkeypatch):
    import sparsevis.envs as envs
    import sparsevis.evaluation.rollout as rollout

    def fail(*a, **k):
        raise AssertionError("simulation started before the checkpoint was checked")

    monkeypatch.setattr(rollout, "run_scenario", fail)
    monkeypatch.setattr(envs, "make_env", fail)


def test_missing_checkpoint_is_a_clear_error_before_simulation(evaluate_with, no_simulation, tmp_path):
    with pytest.raises(EvaluationError, match="checkpoint not found.*nope.pt"):
        evaluate_with("checkpoint=" + str(tmp_path / "nope.pt"), "scenario=stairs_v06", out=tmp_path / "o")
    assert not (tmp_path / "o").exists()
    with pytest.raises(EvaluationError, match="needs checkpoint=PATH"):
        evaluate_with("scenario=stairs_v06", out=tmp_path / "o")


def test_incompatible_checkpoint_is_a_clear_error_before_simulation(evaluate_with, no_simulation, tmp_path):
    path = tmp_path / "foreign.pt"
    torch.save({"state_dict": {}}, path)
    with pytest.raises(EvaluationError, match="incompatible checkpoint.*not a sparsevis policy"):
        evaluate_with(f"checkpoint={path}", "scenario=stairs_v06", out=tmp_path / "o")
    path.write_text("not a torch file")
    with pytest.raises(EvaluationError, match="incompatible checkpoint"):
        evaluate_with(f"checkpoint={path}", "scenario=stairs_v06", out=tmp_path / "o")
    assert not (tmp_path / "o").exists()


# Issue 15's env rows, and the evaluation's own numbers: one rule (sparsevis.config.check_finite)
# refuses an inf or nan anywhere in the evaluation config, before the checkpoint is loaded.
@pytest.mark.parametrize("policy", ["policy=scripted", "checkpoint=anymal_b_delta"])
@pytest.mark.parametrize(
    "override",
    [
        "env.reward.c_v=nan",
        "env.robot.kp=inf",
        "env.episode_length_s=inf",
        "episode_length_s=inf",
        "vx=nan",
        "scenario.vx=nan",
        "skip_s=inf",
    ],
)
def test_a_non_finite_value_is_refused_naming_key_value_and_what_is_allowed(
    evaluate_with, no_simulation, tmp_path, policy, override
):
    with pytest.raises(EvaluationError) as err:
        evaluate_with(policy, "scenario=stairs_v06", override, out=tmp_path / "o")
    assert str(err.value) == f"{override} must be a finite number (no config key takes inf or nan)"
    assert not (tmp_path / "o").exists()


def test_a_policy_file_is_evaluated_deterministically(evaluate_with, tmp_path):
    torch.manual_seed(0)
    path = _saved_policy(tmp_path / "run7" / "policy.pt", lambda env_cfg: None)
    runs = [
        evaluate_with(
            f"checkpoint={path}",
            "scenario=stairs_v06",
            "repetitions=2",
            "episode_length_s=1.3",
            "plots=false",
            "env.termination.max_tilt=1.5",
            out=tmp_path / f"o{i}",
        )[0]
        for i in range(2)
    ]
    a, b = (r["summaries"]["stairs_v06"] for r in runs)
    assert a["vx_mean"] == b["vx_mean"] and a["yaw_mse"] == b["yaw_mse"]
    manifest = json.loads(_read(tmp_path / "o0" / "evaluation.json"))
    assert manifest["checkpoint"] == str(path) and manifest["meta"] == {"stage": "test"}
    env_used = _read(tmp_path / "o0" / "scenarios" / "stairs_v06" / "env.yaml")
    assert "max_tilt: 1.5" in env_used  # command-line env.* overrides reach the checkpoint's env


def _saved_policy(path, edit_env):
    from sparsevis.config import to_container
    from sparsevis.envs.batched import N_ACTIONS
    from sparsevis.envs.task import PROPRIO_DIM
    from sparsevis.evaluation.plan import compose_evaluate
    from sparsevis.policy import build_actor_critic, network_config, policy_payload

    cfg, _ = compose_evaluate(["policy=scripted"])
    env_cfg, t_cfg = to_container(cfg.env), to_container(cfg.transforms)
    edit_env(env_cfg)
    policy_cfg = {
        "name": "perceptual",
        "obs_keys": ["proprio", "rays"],
        "hidden": [16],
        "init_std": 1.0,
        "min_std": 0.2,
    }
    actor, critic, _ = build_actor_critic(network_config(policy_cfg), {"proprio": PROPRIO_DIM, "rays": 11}, N_ACTIONS)
    path.parent.mkdir(parents=True, exist_ok=True)
    torch.save(policy_payload(actor, critic, policy_cfg, env_cfg, t_cfg, {"stage": "test"}), path)
    return path


def test_a_checkpoint_is_measured_on_the_papers_course_not_on_its_training_course(tmp_path):
    """Session 8's reach arm trained with the first riser 0.5-1.0 m away and was evaluated
    there, while its control met the paper's 1-2 m: the test course (obstacles, fall test,
    spawn, runaway limits) is the evaluation's; the policy's robot and sensor stay its own."""
    from sparsevis.evaluation.plan import compose_evaluate, evaluate_settings, resolve_policy

    def training_course(env):
        env["terrain"]["start_x"] = [0.5, 1.0]
        env["terrain"]["stairs"]["riser"] = [0.05, 0.14]
        env["termination"]["contact_bodies"] = ["base"]
        env["spawn_height"] = 0.55
        env["robot"]["kp"] = 60.0

    path = _saved_policy(tmp_path / "run" / "policy.pt", training_course)
    overrides = [f"checkpoint={path}", "scenario=stairs_v06"]
    cfg, _ = compose_evaluate(overrides)
    _, env, *_ = resolve_policy(*evaluate_settings(cfg), overrides)
    assert env["terrain"]["start_x"] == [1.0, 2.0] and env["terrain"]["stairs"]["riser"] == [0.10, 0.20]
    assert "LF_THIGH" in env["termination"]["contact_bodies"] and env["spawn_height"] == 0.50
    assert env["robot"]["kp"] == 60.0  # what the policy was trained to drive

    overrides.append("env.terrain.start_x=[0.5,1.0]")  # the command line still names any course
    cfg, _ = compose_evaluate(overrides)
    _, env, *_ = resolve_policy(*evaluate_settings(cfg), overrides)
    assert env["terrain"]["start_x"] == [0.5, 1.0] and env["terrain"]["stairs"]["riser"] == [0.10, 0.20]


def test_default_output_dir_is_named_after_checkpoint_and_study():
    from sparsevis.evaluation.plan import default_out, policy_name_of
    from sparsevis.evaluation.scenarios import load_study

    assert policy_name_of("runs/r1/checkpoints/last.pt") == "r1-last"
    assert policy_name_of("runs/r1/policy.pt") == "r1-policy"
    assert default_out("r1-last", load_study("table3")) == os.path.join("runs/eval", "r1-last", "table3")


def test_turning_and_ablation_layouts_end_to_end(evaluate_with, tmp_path):
    result, out = evaluate_with(
        "policy=scripted", "study=turning", "only=[turning_vx05]", "plots=false", *SMALL, out=tmp_path / "turn"
    )
    md = _read(os.path.join(out, "table.md"))
    assert tables.parse_header(md) == [
        "Task",
        "Success Rate",
        "v\u0304x [m/s]",
        "v\u0304y [m/s]",
        "\u03c8\u0307 [deg/s]",
    ]
    # psi_ref is kept 0.3 rad ahead: the yaw error is 0.3 rad = 17.19 deg at every step.
    assert result["summaries"]["turning_vx05"]["yaw_mean"] == pytest.approx(17.19, abs=0.01)

    result, out = evaluate_with(
        "policy=scripted",
        "study=ablation",
        "only=[flat_vx07,flat_vx07_ablate8-11]",
        "plots=false",
        *SMALL,
        out=tmp_path / "abl",
    )
    md = _read(os.path.join(out, "table.md"))
    assert tables.parse_header(md) == ["Ablated rays", "Flat ground, vx = 0.7, vy = 0"]
    assert "| none | 100% |" in md and "| 8-11 | 100% |" in md
    used = _read(os.path.join(out, "scenarios", "flat_vx07_ablate8-11", "transforms.yaml"))
    assert "rays:\n  - 8\n  - 9\n  - 10\n  - 11\n" in used


def test_a_training_policy_config_is_not_an_evaluation_policy(evaluate_with, no_simulation, tmp_path):
    # conf/policy/ holds the training networks; evaluate adds checkpoint and scripted to it.
    with pytest.raises(EvaluationError, match="policy='perceptual' is not an evaluation policy"):
        evaluate_with("policy=perceptual", "scenario=flat_vx05", out=tmp_path / "o")


def _episode_distances(out: str, scenario: str) -> list[float]:
    import csv as _csv

    with open(os.path.join(out, "scenarios", scenario, "episodes.csv"), newline="") as f:
        return [float(r["distance_m"]) for r in _csv.DictReader(f)]


def test_repetitions_on_flat_ground_differ_by_their_initial_state(evaluate_with, tmp_path):
    """conf/evaluate.yaml's init_noise makes the repetitions of a deterministic policy on flat
    ground distinct episodes; with init_noise=null they are one episode repeated."""
    common = (
        "policy=scripted",
        "scenario=flat_vx05",
        "repetitions=3",
        "episode_length_s=1",
        "plots=false",
        "save_trajectories=false",
    )
    _, out = evaluate_with(*common, out=tmp_path / "noisy")
    noisy = _episode_distances(out, "flat_vx05")
    _, out = evaluate_with(*common, "init_noise=null", out=tmp_path / "plain")
    plain = _episode_distances(out, "flat_vx05")
    assert len(set(noisy)) == 3
    assert len(set(plain)) == 1
    # the command line's env.init_noise wins over the evaluation's
    result, out = evaluate_with(
        *common, "env.init_noise.joint_pos=0", "env.init_noise.base_yaw=0", out=tmp_path / "cli"
    )
    assert _episode_distances(out, "flat_vx05") == plain


def test_a_fall_is_recorded_with_the_test_it_failed(evaluate_with, tmp_path):
    """A fall's record names the fall test that ended it: with the minimum base height raised
    above the standing height (0.46 m), standing still fails the height test and nothing else."""
    result, out = evaluate_with(
        "policy=scripted",
        "scenario=flat_vx05",
        "repetitions=3",
        "episode_length_s=1",
        "plots=false",
        "save_trajectories=false",
        "env.termination.min_base_height=0.6",
        out=tmp_path / "fall",
    )
    episodes = _csv(os.path.join(out, "scenarios", "flat_vx05", "episodes.csv"))
    assert [(e["end_reason"], e["fall_cause"]) for e in episodes] == [("fall", "height")] * 3
    row = result["summaries"]["flat_vx05"]
    assert row["fall_rate"] == 1.0 and row["fall_causes"] == "height 3"
    # without the raised threshold nobody falls and no cause is recorded
    result, out = evaluate_with(
        "policy=scripted",
        "scenario=flat_vx05",
        "repetitions=3",
        "episode_length_s=1",
        "plots=false",
        "save_trajectories=false",
        out=tmp_path / "stand",
    )
    assert all(e["fall_cause"] == "" for e in _csv(os.path.join(out, "scenarios", "flat_vx05", "episodes.csv")))
    assert result["summaries"]["flat_vx05"]["fall_causes"] == ""
