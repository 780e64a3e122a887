"""``python -m sparsevis.demo`` and loading shipped policies by name."""

from __future__ import annotations

import os

import pytest

import sparsevis
from sparsevis import demo
from sparsevis.policy import shipped_policies


def test_the_demo_policy_is_shipped_and_loads_by_name():
    assert demo.DEMO_POLICY in shipped_policies()
    by_name = sparsevis.load_policy(demo.DEMO_POLICY)
    assert os.path.samefile(by_name.path, shipped_policies()[demo.DEMO_POLICY] / "policy.pt")


def test_an_unknown_policy_name_lists_the_shipped_ones():
    with pytest.raises(FileNotFoundError, match=rf"'anymal_x' does not exist; shipped policies: .*{demo.DEMO_POLICY}"):
        sparsevis.load_policy("anymal_x")


def test_demo_overrides_replace_the_demos_choices():
    got = demo.demo_overrides(["repetitions=2"], now=0)
    assert got[:4] == [
        f"checkpoint={demo.DEMO_POLICY}",
        "study=demo",
        "video=true",
        f"video_opts.scenarios={demo.DEMO_VIDEOS}",
    ]
    assert got[4].startswith("out=runs/demo/") and got[5:] == ["repetitions=2"]
    # one scenario replaces the demo's study (and is the one filmed)
    got = demo.demo_overrides(["scenario=flat_vx05", "episode_length_s=2"], now=0)
    assert got[:3] == [f"checkpoint={demo.DEMO_POLICY}", f"repetitions={demo.DEMO_REPETITIONS}", "video=true"]
    assert got[3].startswith("out=runs/demo/") and got[4:] == ["scenario=flat_vx05", "episode_length_s=2"]


def test_the_demo_study_runs_flat_both_ways_ramp_and_stairs_and_films_two(tmp_path):
    from sparsevis.evaluation.plan import compose_evaluate, evaluate_settings, resolve_study

    overrides = demo.demo_overrides([f"out={tmp_path}"])
    cfg, choices = compose_evaluate(overrides)
    study = resolve_study(evaluate_settings(cfg)[0], choices)
    assert [(s.terrain, s.vx) for s in study.scenarios] == [
        ("flat", 0.5),
        ("flat", -0.5),
        ("ramp", 0.6),
        ("stairs", 0.6),
        ("stairs", 0.6),
    ]
    # the paper's stairs (10-20 cm risers) and the low ones the shipped policy climbs
    assert [s.terrain_params.get("riser") for s in study.scenarios[3:]] == [[0.10, 0.20], [0.02, 0.05]]
    assert all(s.repetitions == demo.DEMO_REPETITIONS for s in study.scenarios)
    assert list(cfg.video_opts.scenarios) == ["flat_vxm05", "stairs_low_v06"] and cfg.video


def test_demo_writes_the_table_and_a_video_into_a_new_directory(tmp_path):
    out = tmp_path / "demo"
    result = demo.main(["scenario=flat_vx05", "repetitions=2", "episode_length_s=2", f"out={out}"])
    assert "Flat ground, vx = 0.5" in result["table"]
    summary = result["summaries"]["flat_vx05"]
    assert summary["success_rate"] == 1.0  # the shipped policy walks 2 s on flat ground
    videos = [f for f in result["files"] if f.endswith(".mp4")]
    assert videos and os.path.getsize(out / videos[0]) > 10_000
    assert (out / "config.yaml").exists()
    # a second demo into the same directory is refused, the first result is kept
    with pytest.raises(SystemExit) as err:
        demo.main(["scenario=flat_vx05", "repetitions=2", f"out={out}"])
    assert err.value.code == 2
    assert os.path.getsize(out / videos[0]) > 10_000


def test_demo_refuses_an_unknown_scenario_before_simulating(tmp_path, capsys):
    with pytest.raises(SystemExit) as err:
        demo.main(["scenario=stairz", f"out={tmp_path / 'demo'}"])
    assert err.value.code == 2
    assert "stairz" in capsys.readouterr().err
    assert not (tmp_path / "demo").exists()


def test_export_policy_writes_a_loadable_directory_and_refuses_to_overwrite(tmp_path):
    from sparsevis.policy import export_policy

    src = shipped_policies()[demo.DEMO_POLICY]
    dest = export_policy(src, tmp_path / "mine", description="A copy for the test.")
    again = sparsevis.load_policy(dest)
    original = sparsevis.load_policy(src)
    assert again.meta == original.meta and again.obs_keys == original.obs_keys
    for key, value in original.actor.state_dict().items():
        assert (again.actor.state_dict()[key] == value).all()
    readme = (dest / "README.md").read_text()
    assert "A copy for the test." in readme and f"stage: {original.meta['stage']}" in readme
    assert "env:" in (dest / "config.yaml").read_text()
    with pytest.raises(FileExistsError, match="mine"):
        export_policy(src, dest)
