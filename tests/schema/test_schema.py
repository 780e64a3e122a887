"""The typed schemas of conf/ (sparsevis/schema/, issue 15 item 1): what composition refuses,
the schema defaults against the YAML, old saved configs, and the optional groups."""

from __future__ import annotations

import copy
import math
import subprocess
import sys
from pathlib import Path

import pytest
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

from _config_leaves import FINITE, with_leaf
from sparsevis.config import compose, config_dir, to_container
from sparsevis.envs import make_env
from sparsevis.envs.factory import default_env_config, upgrade_env_config, validate_env_config
from sparsevis.schema import SCHEMAS, ConfigError, CurriculumConfig, EnvConfig, StageConfig, TransformsConfig, checked

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture
def no_build(monkeypatch):
    """make_env fails loudly if it gets as far as building an environment."""
    import sparsevis.envs.batched as batched

    def refuse(*args, **kwargs):
        raise AssertionError("LocomotionEnv construction started: the config passed validation")

    monkeypatch.setattr(batched, "LocomotionEnv", refuse)


# ---------------------------------------------------------------- issue 15's rows, one test each
@pytest.mark.parametrize(
    "override",
    [
        "algo.lr=inf",
        "algo.entropy_coeff=nan",
        "env.reward.c_v=nan",
        "env.robot.kp=inf",
        "max_hours=nan",
        "env.episode_length_s=inf",
    ],
)
def test_a_non_finite_value_is_refused_at_composition(override):
    with pytest.raises(ValueError) as info:
        compose("train", [override])
    assert str(info.value) == f"{override} {FINITE}"


@pytest.mark.parametrize("override", ["algo.lr=inf", "max_hours=nan", "env.robot.kp=inf"])
def test_a_non_finite_value_is_refused_by_train_before_any_work(tmp_path, override):
    """The same rows given to train() as a plain dict (what @hydra.main hands it)."""
    from sparsevis.train import train

    key, value = override.split("=")
    cfg = with_leaf(to_container(compose("train", ["env.num_envs=2", "collector.workers=1"])), key, float(value))
    with pytest.raises(ValueError) as info:
        train(cfg, tmp_path / "run")
    assert str(info.value) == f"{override} {FINITE}"
    assert not (tmp_path / "run").exists()


def test_make_env_refuses_a_nan_command(no_build):
    with pytest.raises(ValueError) as info:
        make_env(vx=float("nan"))
    assert str(info.value) == f"env.task.vx=nan {FINITE}"


# ---------------------------------------------------------------- unknown, missing, wrong type
def test_an_unknown_key_is_refused_at_composition():
    # a plain override: Hydra's own refusal, OmegaConf's message as its cause
    with pytest.raises(ConfigCompositionException, match=r"Could not override 'env\.robot\.kpp'") as info:
        compose("train", ["env.robot.kpp=1"])
    assert "Key 'kpp' not in 'RobotConfig'" in str(info.value.__cause__)
    # '+' adds a key even to a structured config; compose() checks the result against the schema
    with pytest.raises(
        ConfigError,
        match=r"^env\.robot\.kpp=1: Key 'kpp' not in 'RobotConfig' "
        r"\(did you mean 'kp'\?\); allowed: action_clip, ",
    ):
        compose("train", ["+env.robot.kpp=1"])
    with pytest.raises(ConfigError, match=r"^foo=1: Key 'foo' not in 'EvaluateConfig'"):
        compose("evaluate", ["+foo=1"])


def test_an_unknown_key_in_a_yaml_file_is_refused_at_composition(tmp_path):
    from hydra import compose as hydra_compose, initialize_config_dir

    (tmp_path / "typo.yaml").write_text("defaults: [make_env_schema, _self_]\nenv:\n  robot: {kpp: 50.0}\n")
    with initialize_config_dir(config_dir=str(tmp_path), version_base="1.3"):
        with pytest.raises(ConfigCompositionException) as info:
            hydra_compose(config_name="typo")
    msg = str(info.value)  # "In 'typo': ConfigKeyError raised while composing config: ..."
    assert "Key 'kpp' not in 'RobotConfig'" in msg and "full_key: env.robot.kpp" in msg


def test_a_missing_key_is_refused_at_composition(tmp_path):
    with pytest.raises(ConfigError, match=r"^config key env\.robot\.kp is missing"):
        compose("train", ["env.robot.kp=???"])
    # a YAML file that lacks keys of its schema
    from hydra import initialize_config_dir

    (tmp_path / "partial.yaml").write_text("defaults: [make_env_schema, _self_]\nenv: {num_envs: 4}\n")
    with initialize_config_dir(config_dir=str(tmp_path), version_base="1.3"):
        from hydra import compose as hydra_compose

        cfg = hydra_compose(config_name="partial")
    from sparsevis.config import check_config_schema

    with pytest.raises(ConfigError, match=r"config key env\.control_dt is missing.*'env\.episode_length_s'"):
        check_config_schema("make_env", cfg)


def test_a_missing_key_of_an_env_dict_is_refused_before_building(no_build):
    cfg = default_env_config()
    del cfg["reward"]["c_tau"]
    with pytest.raises(ConfigError, match=r"^config key env\.reward\.c_tau is missing"):
        make_env(cfg)


def test_a_wrong_type_is_refused_at_composition(no_build):
    with pytest.raises(ConfigCompositionException, match=r"env\.robot\.kp=abc") as info:
        compose("train", ["env.robot.kp=abc"])
    cause = str(info.value.__cause__)
    assert "Value 'abc' of type 'str' could not be converted to Float" in cause
    assert "full_key: env.robot.kp" in cause
    with pytest.raises(ConfigCompositionException, match=r"algo\.epochs=1\.5"):
        compose("train", ["algo.epochs=1.5"])
    cfg = default_env_config()
    cfg["terrain"]["stairs"]["n_steps"] = "four"
    with pytest.raises(
        ConfigError,
        match=r"^env\.terrain\.stairs\.n_steps='four': Value 'four' of type "
        r"'str' could not be converted to Integer",
    ):
        make_env(cfg)


# ---------------------------------------------------------------- the schemas and the YAML
def test_every_schema_is_registered_when_the_entry_points_are_imported():
    code = (
        "import importlib, sys; importlib.import_module(sys.argv[1]); "
        "from hydra.core.config_store import ConfigStore; repo = ConfigStore.instance().repo; "
        "print(all(n + '.yaml' in (repo if g is None else repo[g.split('/')[0]]) "
        "for g, n, _ in __import__('sparsevis.schema', fromlist=['SCHEMAS']).SCHEMAS))"
    )
    for module in ("sparsevis.train", "sparsevis.evaluate", "sparsevis.config"):
        out = subprocess.run([sys.executable, "-c", code, module], capture_output=True, text=True, timeout=300)
        assert out.stdout.strip() == "True", (module, out.stderr[-2000:])
    assert {name for _, name, _ in SCHEMAS} >= {"train_schema", "evaluate_schema", "env_schema", "ppo_schema"}


def _defaults(schema) -> dict:
    """The leaves of a schema that have a default (MISSING ones left out)."""
    node = OmegaConf.structured(schema)
    out = {}

    def walk(n, path):
        for key in n.keys():
            p = f"{path}.{key}" if path else str(key)
            if OmegaConf.is_missing(n, key):
                continue
            v = n[key]
            if OmegaConf.is_dict(v) and len(v):
                walk(v, p)
            else:
                out[p] = OmegaConf.to_container(v) if OmegaConf.is_config(v) else v

    walk(node, "")
    return out


def _at(cfg, path):
    for part in path.split("."):
        cfg = cfg[part]
    return cfg


@pytest.mark.parametrize(
    "schema, yaml",
    [
        (EnvConfig, lambda: to_container(compose("make_env"))["env"]),
        (TransformsConfig, lambda: to_container(compose("train"))["transforms"]),
        (CurriculumConfig, lambda: to_container(compose("train"))["curriculum"]),
        (StageConfig, lambda: to_container(compose("train"))["curriculum"]["stages"]["warmup"]),
    ],
)
def test_schema_defaults_are_the_yaml_values(schema, yaml):
    """The YAML files hold every default; a schema default exists only where old saved
    configs need one, and equals the YAML's (name: null means the stage's key)."""
    values = yaml()
    for path, default in _defaults(schema).items():
        if schema is StageConfig and path == "name":
            continue
        assert _at(values, path) == default, path


def test_the_composed_configs_are_typed():
    cfg = compose("train")
    assert OmegaConf.get_type(cfg).__name__ == "TrainConfig"
    assert OmegaConf.get_type(cfg.env.robot).__name__ == "RobotConfig"
    assert OmegaConf.get_type(cfg.env.terrain.stairs).__name__ == "StairsTerrain"
    assert OmegaConf.get_type(cfg.curriculum.stages.alpha).__name__ == "StageConfig"
    assert OmegaConf.get_type(compose("train", ["policy=blind"]).policy).__name__ == "NetworkPolicyConfig"
    assert OmegaConf.get_type(compose("evaluate", ["scenario=stairs_v06"]).scenario).__name__ == "ScenarioConfig"
    assert OmegaConf.get_type(compose("evaluate", ["study=table3"]).study).__name__ == "StudyConfig"


def test_the_optional_groups_still_compose():
    assert compose("train").env.terrain_levels is None
    levels = compose("train", ["+terrain_levels=legged_gym"]).env.terrain_levels
    assert to_container(levels)["rule"] == "legged_gym" and to_container(levels)["n_levels"] == 10
    cfg = compose("train", ["+contacts=legged_gym", "+feet_air_time=legged_gym"])
    assert list(cfg.env.termination.contact_bodies) == ["base"] and cfg.env.reward.c_collision == -1.0
    assert cfg.env.reward.c_feet_air_time == 2.0
    assert compose("train", ["curriculum=uniform"]).curriculum.order == ["uniform"]
    assert compose("train", ["curriculum=paper_budget"]).curriculum.stages.alpha.max_frames == 5_000_000
    inline = compose(
        "train",
        [
            "env.terrain_levels={n_levels: 10, start_level: 0, promote_distance: 1.0, "
            "params: {stairs: {riser: [0.02, 0.20]}}}"
        ],
    ).env.terrain_levels
    validate_env_config({**to_container(compose("make_env"))["env"], "terrain_levels": to_container(inline)})


# ---------------------------------------------------------------- old saved configs
def _saved_env_configs():
    out = []
    for path in sorted((REPO / "policies").glob("*/config.yaml")) + sorted(
        (REPO / "results" / "training").glob("*/config.yaml")
    ):
        saved = OmegaConf.to_container(OmegaConf.load(path))
        if "env" in saved:
            out.append(pytest.param(saved["env"], id=str(path.relative_to(REPO))))
    return out


@pytest.mark.parametrize("saved", _saved_env_configs())
def test_old_saved_env_configs_load_over_the_schema(saved):
    """Shipped policies and committed runs, saved before some keys existed: merged over the
    schema they keep every saved value and get the schema's default for the rest."""
    upgraded = upgrade_env_config(copy.deepcopy(saved))
    assert validate_env_config(copy.deepcopy(saved)) == upgraded

    def same(old, new, path=""):
        for key, value in old.items():
            if isinstance(value, dict):
                same(value, new[key], f"{path}{key}.")
            else:
                assert new[key] == value, f"{path}{key}"

    same(saved, upgraded)
    schema_defaults = _defaults(EnvConfig)
    for path, default in schema_defaults.items():
        try:
            _at(saved, path)
        except KeyError:
            assert _at(upgraded, path) == default, path


def test_a_shipped_policy_loads_with_its_saved_config():
    import sparsevis

    # anymal_b_gamma was saved before runaway, the swing reward and terrain levels existed
    old = sparsevis.load_policy("anymal_b_gamma")
    assert "runaway" not in old.env_cfg and "terrain_levels" not in old.env_cfg
    env = upgrade_env_config(old.env_cfg)
    assert env["runaway"] == {"max_speed": 50.0, "min_height": -1.0, "max_height": 20.0}
    assert env["reward"]["c_feet_air_time"] == 0.0 and env["terrain_levels"] is None
    # anymal_b_delta was trained with legged_gym's levels and revisits: they come back as saved
    levels = upgrade_env_config(sparsevis.load_policy("anymal_b_delta").env_cfg)["terrain_levels"]
    assert levels["rule"] == "legged_gym" and levels["revisit_fraction"] == 0.2


def test_checked_names_key_value_and_allowed_keys():
    with pytest.raises(
        ConfigError,
        match=r"^env\.reward\.c_taux=1: Key 'c_taux' not in 'RewardConfig' "
        r"\(did you mean 'c_tau'\?\); allowed: base_height_target, c_base_height, c_collision",
    ):
        checked(EnvConfig, {"reward": {"c_taux": 1}}, "env")
    assert math.isclose(checked(TransformsConfig, {"noise": {"std": 0.03}})["noise"]["std"], 0.03)
    assert config_dir().endswith("conf")
