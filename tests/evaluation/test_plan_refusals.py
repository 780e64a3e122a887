"""What the evaluation's schemas refuse in the plan, before anything is loaded, written or
simulated (sparsevis/schema/evaluate.py: EvaluateConfig, VideoOptions, ScenarioRunConfig;
schema/policy.py: the scripted gait), each message naming the key and the value."""

from __future__ import annotations

import pytest

from sparsevis.evaluation.plan import compose_evaluate, plan_evaluation
from sparsevis.evaluation.scenarios import EvaluationError, load_scenario

SCRIPTED = ("policy=scripted", "scenario=flat_vx05")


def _refusal(tmp_path, *overrides: str) -> str:
    cfg, choices = compose_evaluate(list(overrides))
    with pytest.raises(EvaluationError) as err:
        plan_evaluation(cfg, choices, list(overrides), out=str(tmp_path / "out"))
    assert not (tmp_path / "out").exists()
    return str(err.value)


@pytest.mark.parametrize(
    "overrides, message",
    [
        (
            ("ablate=[3,12]",),
            "scenario 'flat_vx05': transforms.ablation.rays=[3, 12] (the scenario's ablate, unless the command "
            "line set it) names rays [12] beyond the sensor's env.sensor.n_rays=11",
        ),
        (
            ("transforms.ablation.rays=[14]",),
            "scenario 'flat_vx05': transforms.ablation.rays=[14] (the scenario's ablate, unless the command "
            "line set it) names rays [14] beyond the sensor's env.sensor.n_rays=11",
        ),
        # the base env's relations are checked on each scenario's env (EvaluateConfig.env)
        (
            ("env.control_dt=0.013",),
            "scenario 'flat_vx05': env.control_dt=0.013 must be a multiple of env.physics_dt=0.0025",
        ),
        (("policy.gait=hop",), "policy.gait='hop' must be one of ['stand', 'trot']"),
        (("env.robot.action_scale=0",), "env.robot.action_scale=0.0 must be > 0"),
        (("env.control_dt=0",), "env.control_dt=0.0 must be > 0 s"),
        (("video_opts.frame_every=0",), "video_opts.frame_every=0 must be an integer >= 1"),
        (
            ("video_opts.width=321",),
            "video_opts.width=321, video_opts.height=240: H.264 (yuv420p) needs even sizes",
        ),
        (("batch_envs=0",), "batch_envs=0 must be an integer >= 1"),
    ],
)
def test_a_bad_value_is_refused_by_the_plan(overrides, message, tmp_path):
    assert _refusal(tmp_path, *SCRIPTED, *overrides) == message


def test_a_bad_sensor_pipeline_is_refused_naming_its_scenario(tmp_path):
    message = _refusal(tmp_path, *SCRIPTED, "transforms.noise.std=-1")
    assert "flat_vx05" in message and "std" in message and "-1" in message


@pytest.mark.parametrize(
    "overrides, given",
    [(("policy=scripted",), "both null"), (("policy=scripted", "study=table3", "scenario=stairs_v06"), "both set")],
)
def test_exactly_one_of_study_and_scenario_is_given(overrides, given, tmp_path):
    message = _refusal(tmp_path, *overrides)
    assert message.startswith(
        f"give exactly one of study=NAME or scenario=NAME (study and scenario are {given}); studies: "
    )
    assert "table3" in message and "stairs_v06" in message  # what may be named


def test_an_unknown_scenario_override_is_refused_naming_the_allowed_keys():
    with pytest.raises(EvaluationError) as err:
        load_scenario("stairs_v06").with_overrides(foo=1)
    assert str(err.value).startswith("scenario.stairs_v06.foo=1: Key 'foo' not in 'ScenarioConfig'; allowed: ablate,")


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"gait": "hop"}, "ScriptedPolicy.gait='hop' must be one of ['stand', 'trot']"),
        ({"control_dt": 0.0}, "ScriptedPolicy.control_dt=0.0 must be > 0 s"),
        ({"action_scale": -0.3}, "ScriptedPolicy.action_scale=-0.3 must be > 0"),
        ({"control_dt": float("nan")}, "ScriptedPolicy.control_dt=nan must be a finite number"),
    ],
)
def test_scripted_policy_built_directly_holds_its_arguments_to_the_schemas(kwargs, message):
    # the same rules as policy.gait, env.control_dt and env.robot.action_scale on the config path
    from sparsevis.evaluation.scripted import ScriptedPolicy

    with pytest.raises(ValueError) as err:
        ScriptedPolicy(**{"gait": "trot", **kwargs})
    assert str(err.value).startswith(message)
    assert ScriptedPolicy("trot").gait == "trot"
