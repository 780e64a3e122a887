"""Every scenario and study config composes, matches the paper, and builds its environment."""

from __future__ import annotations

import numpy as np
import pytest
from hydra.errors import MissingConfigException
from torchrl.envs import TransformedEnv

from sparsevis.config import plain_config, to_container
from sparsevis.envs import make_env
from sparsevis.envs.terrain import generate_terrain_from_config
from sparsevis.evaluation.plan import compose_evaluate, evaluate_settings, resolve_study
from sparsevis.evaluation.scenarios import (
    EvaluationError,
    available_scenarios,
    available_studies,
    env_config,
    load_scenario,
    load_study,
    transforms_config,
)
from sparsevis.transforms import sensor_pipeline

# The paper's test conditions, written out here independently of conf/scenario.
TABLE3 = [
    ("stairs", 0.8, 0.0),
    ("stairs", 0.6, 0.0),
    ("stairs", 0.4, 0.0),
    ("ramp", 0.8, 0.0),
    ("ramp", 0.6, 0.0),
    ("ramp", 0.4, 0.0),
    ("step", 0.8, 0.0),
    ("step", 0.6, 0.0),
    ("step", 0.4, 0.0),
    ("flat", 0.7, 0.0),
    ("flat", -0.7, 0.0),
    ("flat", 0.5, 0.0),
    ("flat", -0.5, 0.0),
    ("flat", 0.0, 0.3),
    ("flat", 0.0, -0.3),
    ("flat", 0.3, 0.3),
    ("flat", -0.5, -0.3),
]
TABLE4_NOISE = [0.01, 0.03, 0.07, 0.11, 0.15]
TABLE5 = [("barriers", "end"), ("ditches", "end"), ("alternating_stairs", "end"), ("alternating_stairs", "first_block")]
SCENARIOS = available_scenarios()


def test_there_are_scenarios_and_the_five_studies():
    # Table III's 17 rows, Table V's 4, stairs_low_v06; Table IV is a noise grid over stairs_v06
    assert len(SCENARIOS) >= 17 + 4 + 1
    assert set(available_studies()) >= {"table3", "table4", "table5", "ablation", "turning"}


@pytest.mark.parametrize("name", SCENARIOS)
def test_scenario_composes_and_builds_its_env(name):
    cfg, choices = compose_evaluate(["policy=scripted", f"scenario={name}"])
    assert choices["scenario"] == name
    (s,) = resolve_study(evaluate_settings(cfg)[0], choices).scenarios
    assert s.name == name and s.repetitions == 60
    ecfg = env_config(s, plain_config(cfg)["env"], num_envs=1)
    env = TransformedEnv(make_env(ecfg, seed=0), sensor_pipeline(transforms_config(s, plain_config(cfg)["transforms"])))
    try:
        td = env.reset()
        assert env.base_env.tasks[0].terrain.kind == s.terrain
        assert td["task", "command"][0, :2].tolist() == pytest.approx([s.vx, s.vy])
        rays = td["rays"]
        assert bool(((rays >= 0.1) & (rays <= 8.0)).all())  # the clipped sensor range
        for r in s.ablate:
            assert rays[0, r - 1].item() == pytest.approx(0.1)
        td["action"] = env.action_spec.zero()
        out = env.step(td)["next"]
        assert not out["done"].any()
    finally:
        env.close()


def test_table3_scenarios_are_the_papers_rows_in_order():
    study = load_study("table3")
    assert study.layout == "table3"
    assert [(s.terrain, s.vx, s.vy) for s in study.scenarios] == TABLE3
    for s in study.scenarios:
        assert s.noise_std == 0.0 and s.ablate == () and s.yaw_lead is None
        if s.terrain in ("stairs",):
            assert list(s.terrain_params["riser"]) == [0.10, 0.20]
        if s.terrain == "step":
            assert list(s.terrain_params["height"]) == [0.10, 0.20]
        if s.terrain == "ramp":
            assert list(s.terrain_params["slope_deg"]) == [5.0, 11.0]
        if s.terrain == "flat":
            assert s.episode_length_s == 10.0


def test_table4_is_stairs_06_with_the_papers_noise_levels_and_reference():
    study = load_study("table4")
    assert study.reference == "stairs_v06" and study.layout == "table4"
    rows = [study.scenario(n) for n in study.rows]
    assert [s.noise_std for s in rows] == TABLE4_NOISE
    assert all((s.terrain, s.vx, s.vy) == ("stairs", 0.6, 0.0) for s in rows)
    ref = study.scenario("stairs_v06")
    assert ref.noise_std == 0.0 and "stairs_v06" not in study.rows


def test_table5_is_unseen_terrains_at_06_with_3cm_noise():
    study = load_study("table5")
    assert [(s.terrain, s.goal) for s in study.scenarios] == TABLE5
    assert all(s.vx == 0.6 and s.vy == 0.0 and s.noise_std == 0.03 for s in study.scenarios)


def test_ablation_study_covers_every_ray_alone_and_8_to_11_on_every_seen_terrain():
    study = load_study("ablation")
    variants = {}
    for s in study.scenarios:
        if s.base is not None:
            variants.setdefault(s.base, set()).add(s.ablate)
    expected = {(r,) for r in range(1, 12)} | {(8, 9, 10, 11)}
    assert {study.scenario(b).terrain for b in variants} == {"flat", "step", "ramp", "stairs"}
    assert all(v == expected for v in variants.values())
    assert study.scenario("stairs_v06_ablate8-11").ablate == (8, 9, 10, 11)
    assert study.scenario("stairs_v06").ablate == ()


def test_the_robustness_study_runs_each_fault_at_three_levels_through_the_pipeline():
    study = load_study("robustness")
    faulty = [s for s in study.scenarios if s.sensor_faults]
    assert len(faulty) == 2 * 6 * 3 and {s.base for s in faulty} == {"stairs_v06", "flat_vx05"}
    kinds = {next(iter(s.sensor_faults)) for s in faulty}
    assert kinds == {"dropout", "spikes", "stuck", "bias", "scale", "latency"}
    s = study.scenario("stairs_v06_dropout_p0p2")
    assert s.label == "Stairs, vx = 0.6, vy = 0, dropout p 0.2"
    pipe = sensor_pipeline(transforms_config(s, None))
    assert [type(t).__name__ for t in pipe] == ["RayClip", "RayDropout"] and float(pipe[1].p) == pytest.approx(0.2)
    late = sensor_pipeline(transforms_config(study.scenario("flat_vx05_latency_steps10"), None))
    assert late[-1].steps == 10
    assert not study.scenario("stairs_v06").sensor_faults  # the fault-free rows run too


def test_a_scenario_naming_an_unknown_fault_is_refused_with_the_allowed_ones():
    data = {**load_scenario("stairs_v06").as_dict(), "sensor_faults": {"fog": {"p": 0.1}}}
    data.pop("name")
    from sparsevis.evaluation.scenarios import scenario_from_mapping

    with pytest.raises(ValueError, match=r"sensor_faults.* names \['fog'\]; allowed: \['scale', 'bias'"):
        scenario_from_mapping("foggy", data)


def test_the_dynamics_study_runs_each_physical_change_at_three_levels_in_the_env_config():
    from sparsevis.envs.factory import default_env_config, validate_env_config
    from sparsevis.evaluation.scenarios import env_config

    study = load_study("dynamics")
    changed = [s for s in study.scenarios if s.dynamics]
    assert len(changed) == 2 * 5 * 3 and {s.base for s in changed} == {"stairs_v06", "flat_vx05"}
    s = study.scenario("stairs_v06_payload_kg10")
    assert s.label == "Stairs, vx = 0.6, vy = 0, payload_kg 10"
    base = default_env_config()
    base["randomize"]["friction_scale"] = [0.5, 1.25]  # a policy trained with +randomize=legged_gym
    cfg = validate_env_config(env_config(s, base, 4))
    # the scenario's change alone: the evaluation runs the paper's physics otherwise
    assert cfg["randomize"]["payload_kg"] == [10.0, 10.0] and cfg["randomize"]["friction_scale"] == [1.0, 1.0]
    push = study.scenario("flat_vx05_push_interval_s2_push_velocity1")
    assert env_config(push, base, 4)["randomize"]["push_velocity"] == 1.0


def test_a_scenario_naming_an_unknown_physical_change_is_refused_with_the_allowed_ones():
    data = {**load_scenario("stairs_v06").as_dict(), "dynamics": {"gravity": [5.0, 5.0]}}
    data.pop("name")
    from sparsevis.evaluation.scenarios import scenario_from_mapping

    with pytest.raises(ValueError, match=r"dynamics.* names \['gravity'\]; allowed: \['friction_scale', 'payload_kg'"):
        scenario_from_mapping("heavy", data)


def test_turning_keeps_psi_ref_03_rad_ahead():
    study = load_study("turning")
    assert study.scenarios and all(s.yaw_lead == 0.3 and s.terrain == "flat" for s in study.scenarios)


@pytest.mark.parametrize("name", [n for n in SCENARIOS if load_scenario(n).terrain != "flat"])
def test_episode_is_long_enough_to_finish_the_course(name):
    """Worst case over 200 drawn courses: length >= 1.2 x goal distance / speed + 1 s."""
    s = load_scenario(name)
    cfg, _ = compose_evaluate(["policy=scripted"])
    terrain_cfg = env_config(s, plain_config(cfg)["env"], 1)["terrain"]
    rng = np.random.default_rng(0)
    goal = max(generate_terrain_from_config(s.terrain, rng, terrain_cfg).goals[s.goal] for _ in range(200))
    assert s.episode_length_s >= 1.2 * goal / abs(s.vx) + 1.0


def test_unknown_names_are_refused_with_the_allowed_ones():
    with pytest.raises(MissingConfigException, match="stairs_v06"):
        compose_evaluate(["scenario=stairs_v99"])
    with pytest.raises(MissingConfigException, match="table3"):
        compose_evaluate(["study=table9"])
    # neither study= nor scenario=: EvaluateConfig's relation (tests/evaluation/test_plan_refusals.py)
    cfg, choices = compose_evaluate(["study=table3", "only=[stairs_v07]"])
    with pytest.raises(EvaluationError, match="stairs_v07"):
        resolve_study(evaluate_settings(cfg)[0], choices)


def test_scenario_overrides_apply_to_every_scenario_of_a_study():
    cfg, choices = compose_evaluate(["study=table5", "repetitions=3", "noise_std=0.07", "ablate=[9,8]"])
    study = resolve_study(evaluate_settings(cfg)[0], choices)
    assert all(s.repetitions == 3 and s.noise_std == 0.07 and s.ablate == (8, 9) for s in study.scenarios)
    cfg, choices = compose_evaluate(["scenario=stairs_v06", "scenario.noise_std=0.11"])
    assert resolve_study(evaluate_settings(cfg)[0], choices).scenarios[0].noise_std == 0.11


def test_command_line_sensor_overrides_win_over_the_scenario():
    from sparsevis.evaluation.plan import command_line_values

    overrides = ["scenario=stairs_v06", "scenario.noise_std=0.03", "transforms.noise.std=0.07"]
    cfg, _ = compose_evaluate(overrides)
    s = load_scenario("stairs_v06").with_overrides(noise_std=0.03)
    t = transforms_config(s, {"noise": {"std": 0.0}}, command_line_values(cfg, overrides, "transforms"))
    assert t["noise"]["std"] == 0.07
    assert transforms_config(s, {"noise": {"std": 0.0}})["noise"]["std"] == 0.03


def test_a_policy_trained_with_terrain_levels_is_evaluated_on_the_scenario_sizes():
    """Terrain levels narrow risers to what a robot already climbs: a scenario turns them
    off, so Table III's stairs are the paper's 10-20 cm for every policy."""
    s = load_scenario("stairs_v06")
    cfg, _ = compose_evaluate(["policy=scripted"])
    trained = to_container(cfg.env)
    trained["terrain_levels"] = {
        "n_levels": 10,
        "start_level": 0,
        "promote_distance": 1.0,
        "params": {"stairs": {"riser": [0.02, 0.20]}},
    }
    ecfg = env_config(s, trained, 1)
    assert ecfg["terrain_levels"] is None
    assert ecfg["terrain"]["stairs"]["riser"] == [0.10, 0.20]


def test_the_riser_sweep_covers_2_to_20_cm_in_contiguous_bands_with_distinct_rows():
    study = load_study("risers")
    bands = [s.terrain_params["riser"] for s in study.scenarios]
    assert bands[0][0] == 0.02 and bands[-1][1] == 0.20
    assert all(hi == pytest.approx(lo) for (_, hi), (lo, _) in zip(bands, bands[1:]))
    assert len({s.label for s in study.scenarios}) == len(bands)  # one table row per band
    assert all(s.terrain == "stairs" and s.vx == 0.6 and s.terrain_params["tread"] == 0.30 for s in study.scenarios)
    cfg, _ = compose_evaluate(["policy=scripted"])
    assert env_config(study.scenarios[1], plain_config(cfg)["env"], 1)["terrain"]["stairs"]["riser"] == [0.05, 0.08]
