"""conf/curriculum/stage and conf/curriculum compose with Hydra into the paper's curriculum."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf
from omegaconf.errors import MissingMandatoryValue

from sparsevis.curriculum import (
    CommandRange,
    Curriculum,
    Stage,
    curriculum_from_config,
    stage_from_config,
)

CONF_DIR = Path(__file__).resolve().parents[2] / "conf"
STAGE_FILES = ["warmup", "alpha", "beta", "gamma", "delta", "uniform"]


def expected_stage(name, paper_table, **kw) -> Stage:
    probs, ranges = paper_table[name]
    commands = {k: CommandRange(vx=vx, vy=vy, zero_below=zb) for k, (vx, vy, zb) in ranges.items()}
    return Stage(name=name, terrain_probs=probs, commands=commands, **kw)


def test_paper_curriculum_composes_to_the_papers_stages(paper_cfg, paper_table):
    cur = curriculum_from_config(paper_cfg)
    assert isinstance(cur, Curriculum)
    assert cur.stage_names == ("warmup", "alpha", "beta", "gamma", "delta")
    assert list(paper_cfg.order) == ["warmup", "alpha", "beta", "gamma", "delta"]
    assert cur.min_policy_noise == 0.2
    for stage in cur.stages:
        assert stage == expected_stage(stage.name, paper_table), stage.name
        assert stage.end_on_noise and stage.max_frames is None
    assert cur.index == 0 and not cur.finished


def test_uniform_curriculum_is_one_budgeted_stage(uniform_cfg, paper_table):
    cur = curriculum_from_config(uniform_cfg)
    assert cur.stage_names == ("uniform",)
    (stage,) = cur.stages
    assert stage == expected_stage("uniform", paper_table, max_frames=2_945_000_000, end_on_noise=False)
    # the baseline samples the final stage's tasks: same command ranges as delta
    assert stage.commands == expected_stage("delta", paper_table).commands


@pytest.mark.parametrize("name", STAGE_FILES)
def test_each_stage_file_loads_alone(name, paper_table):
    node = OmegaConf.load(CONF_DIR / "curriculum" / "stage" / f"{name}.yaml")
    stage = stage_from_config(node)
    assert stage.name == name
    assert stage.terrain_probs == paper_table[name][0]


def test_command_line_overrides_reach_one_stage(compose_cfg, paper_cfg):
    root = compose_cfg(
        "paper",
        [
            "curriculum.stages.alpha.terrain_probs.stairs=0.4",
            "curriculum.stages.alpha.terrain_probs.flat=0.4",
            "curriculum.stages.gamma.commands.stairs.vx=[0.2,0.6]",
            "curriculum.min_policy_noise=0.25",
        ],
    )
    cur = curriculum_from_config(root.curriculum)
    ref = curriculum_from_config(paper_cfg)
    alpha, gamma = cur.stages[1], cur.stages[3]
    assert dict(alpha.terrain_probs) == {"flat": 0.4, "step": 0.1, "ramp": 0.1, "stairs": 0.4}
    assert gamma.commands["stairs"].vx == (0.2, 0.6)
    assert cur.min_policy_noise == 0.25
    # nothing else moved
    assert alpha.commands == ref.stages[1].commands
    assert dict(gamma.terrain_probs) == dict(ref.stages[3].terrain_probs)
    for i in (0, 2, 4):
        assert cur.stages[i] == ref.stages[i]


def test_single_probability_override_is_rejected_with_its_sum(compose_cfg):
    root = compose_cfg("paper", ["curriculum.stages.alpha.terrain_probs.stairs=0.4"])
    with pytest.raises(
        ValueError, match=r"^curriculum\.stages\.alpha\.terrain_probs=\{.*\} must sum to 1, got sum 0\.9"
    ):
        curriculum_from_config(root.curriculum)


def test_adding_an_unseen_terrain_from_the_command_line(compose_cfg):
    root = compose_cfg(
        "paper",
        [
            "+curriculum.stages.delta.terrain_probs.barriers=0.1",
            "curriculum.stages.delta.terrain_probs.flat=0.2",
            "+curriculum.stages.delta.commands.barriers={vx:[0.15,0.7],vy:[0,0],zero_below:0}",
        ],
    )
    delta = curriculum_from_config(root.curriculum).stages[-1]
    assert delta.terrains == ("flat", "step", "ramp", "stairs", "barriers")
    assert delta.commands["barriers"] == CommandRange(vx=(0.15, 0.7))


def test_one_stage_alone_from_the_command_line(compose_cfg):
    root = compose_cfg("paper", ["curriculum.start=alpha", "curriculum.stop_after=alpha"])
    cur = curriculum_from_config(root.curriculum)
    assert cur.current_stage.name == "alpha"
    assert cur.observe(0.2, 100)
    assert not cur.advance() and cur.finished
    assert [r.stage for r in cur.history] == ["alpha"]


def test_order_override_drops_stages(compose_cfg):
    root = compose_cfg("paper", ["curriculum.order=[warmup,alpha]"])
    assert curriculum_from_config(root.curriculum).stage_names == ("warmup", "alpha")


def test_uniform_budget_override(compose_cfg):
    root = compose_cfg("uniform", ["curriculum.stages.uniform.max_frames=123456"])
    assert curriculum_from_config(root.curriculum).stages[0].max_frames == 123456


def test_unknown_stage_key_is_a_composition_error(compose_cfg):
    # Hydra itself refuses to set a key that no config defines (without '+')
    with pytest.raises(ConfigCompositionException):
        compose_cfg("paper", ["curriculum.stages.alpha.terrain_prob.stairs=0.4"])


def _paper_dict(paper_cfg):
    return OmegaConf.to_container(paper_cfg, resolve=True)


@pytest.mark.parametrize(
    "edit, match",
    [
        (
            lambda d: d.update(min_noise=0.1),
            r"curriculum\.min_noise=0\.1: Key 'min_noise' not in .*allowed: min_policy_noise",
        ),
        (lambda d: d.pop("min_policy_noise"), r"curriculum\.min_policy_noise is missing"),
        (lambda d: d.pop("order"), r"curriculum\.order is missing"),
        (
            lambda d: d.update(order=["warmup", "zeta"]),
            r"^curriculum\.order=\['warmup', 'zeta'\] names stage\(s\) \['zeta'\] that are not in curriculum\.stages",
        ),
        (lambda d: d.update(order="warmup"), r"curriculum\.order='warmup': .*not a ListConfig, list or tuple"),
        (lambda d: d.update(order=[]), r"^curriculum\.order=\[\] must be a non-empty list of stage names$"),
        (
            lambda d: d["stages"]["beta"].update(terrain_prob={}),
            r"stages\.beta\.terrain_prob=\{\}: Key 'terrain_prob' not in",
        ),
        (
            lambda d: d["stages"]["beta"]["commands"]["flat"].update(vz=[0, 1]),
            r"^curriculum\.stages\.beta\.commands\.flat=\{.*\} has unknown key\(s\) \['vz'\]; allowed: vx, vy, zero_below",
        ),
        (
            lambda d: d["stages"]["beta"]["commands"]["flat"].pop("vy"),
            r"^config key stages\.beta\.commands\.flat\.vy is missing",
        ),
        (
            lambda d: d.update(order=["warmup", "alpha", "warmup"]),
            r"^curriculum\.order=\['warmup', 'alpha', 'warmup'\] must name each stage once, got \['warmup'\]",
        ),
        (
            lambda d: d["stages"]["beta"].update(end_on_noise=False),
            r"^curriculum\.stages\.beta\.end_on_noise=False needs max_frames .*curriculum\.stages\.beta\.max_frames=None",
        ),
        (
            lambda d: d["stages"]["beta"].update(max_frames=0),
            r"^curriculum\.stages\.beta\.max_frames=0 must be an integer >= 1$",
        ),
        (lambda d: d["stages"]["beta"].update(name="b"), r"under key 'beta' has name 'b'"),
        (lambda d: d["stages"]["beta"].pop("commands"), r"stages\.beta\.commands is missing"),
        (lambda d: d["stages"]["beta"]["commands"]["flat"].update(vy=[0, -0.3]), r"lo=0\.0 > hi=-0\.3"),
        (
            lambda d: d["stages"]["gamma"]["terrain_probs"].update(stair=0.1),
            r"^curriculum\.stages\.gamma\.terrain_probs=\{.*\} has unknown terrain\(s\) \['stair'\]",
        ),
        (lambda d: d.update(start="epsilon"), r"unknown stage 'epsilon'; stages are: warmup, alpha"),
        (lambda d: d.update(min_policy_noise=0), r"curriculum\.min_policy_noise=0\.0 must be > 0"),
    ],
)
def test_bad_curriculum_configs_raise_naming_the_value(paper_cfg, edit, match):
    d = _paper_dict(paper_cfg)
    edit(d)
    with pytest.raises(ValueError, match=match):
        curriculum_from_config(d)
    with pytest.raises(ValueError, match=match):  # the same through a DictConfig
        curriculum_from_config(OmegaConf.create(d))


def test_stage_config_needs_a_name():
    node = OmegaConf.load(CONF_DIR / "curriculum" / "stage" / "alpha.yaml")
    del node["name"]
    with pytest.raises(ValueError, match=r"^Stage\.name=None must be a non-empty string"):
        stage_from_config(node)
    assert stage_from_config(node, name="alpha2").name == "alpha2"


def test_missing_mandatory_value_raises(paper_cfg):
    cfg = paper_cfg.copy()
    cfg.stages.alpha.max_frames = "???"
    with pytest.raises(MissingMandatoryValue, match="stages.alpha.max_frames"):
        curriculum_from_config(cfg)


def test_stage_group_selected_at_top_level(tmp_path):
    # a primary config may select one stage directly (e.g. `stage=alpha`) and wrap it
    from hydra import compose, initialize_config_dir

    (tmp_path / "primary.yaml").write_text("defaults:\n  - curriculum/stage@stage: warmup\n  - _self_\n")
    with initialize_config_dir(config_dir=str(tmp_path), version_base="1.3"):
        cfg = compose("primary", overrides=[f"hydra.searchpath=[file://{CONF_DIR}]", "curriculum/stage@stage=alpha"])
    stage = stage_from_config(cfg.stage)
    assert stage.name == "alpha" and stage.terrain_probs["stairs"] == 0.5
    cur = Curriculum([stage], min_policy_noise=0.2)
    assert cur.current_sampler().stage == stage
