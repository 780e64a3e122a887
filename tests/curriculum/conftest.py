"""Shared fixtures of the curriculum tests: the shipped configs, composed as training would."""

from __future__ import annotations

from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from sparsevis.curriculum import curriculum_from_config

CONF_DIR = Path(__file__).resolve().parents[2] / "conf"

# The paper's numbers (Sec. II-C-3, Sec. III-A), written out independently of conf/ so the
# tests pin the configs against the paper.  kind -> (vx range, vy range, zero_below).
_FLAT_WARMUP = ((0.0, 0.7), (0.0, 0.0), 0.15)
_OBSTACLE = ((0.15, 0.7), (0.0, 0.0), 0.0)
_MAIN_P = {"flat": 0.3, "step": 0.1, "ramp": 0.1, "stairs": 0.5}


def _obstacles():
    return {k: _OBSTACLE for k in ("step", "ramp", "stairs")}


PAPER = {
    "warmup": ({"flat": 1.0}, {"flat": _FLAT_WARMUP}),
    "alpha": (_MAIN_P, {"flat": _FLAT_WARMUP, **_obstacles()}),
    "beta": (_MAIN_P, {"flat": ((0.0, 0.7), (-0.3, 0.0), 0.15), **_obstacles()}),
    "gamma": (_MAIN_P, {"flat": ((-0.7, 0.7), (-0.3, 0.0), 0.15), **_obstacles()}),
    "delta": (_MAIN_P, {"flat": ((-0.7, 0.7), (-0.3, 0.3), 0.15), **_obstacles()}),
    "uniform": (
        {"flat": 0.25, "step": 0.25, "ramp": 0.25, "stairs": 0.25},
        {"flat": ((-0.7, 0.7), (-0.3, 0.3), 0.15), **_obstacles()},
    ),
}
PAPER_ORDER = ["warmup", "alpha", "beta", "gamma", "delta"]


def compose_root(tmp_path: Path, curriculum: str = "paper", overrides=()):
    """Compose a throw-away primary config ``defaults: [curriculum: <name>]`` with conf/ on
    the search path (the real conf/train.yaml belongs to the training code)."""
    (tmp_path / "primary.yaml").write_text(f"defaults:\n  - curriculum: {curriculum}\n  - _self_\n")
    with initialize_config_dir(config_dir=str(tmp_path), version_base="1.3"):
        return compose(
            "primary",
            overrides=[f"hydra.searchpath=[file://{CONF_DIR}]", *overrides],
        )


@pytest.fixture(scope="session")
def paper_cfg(tmp_path_factory):
    return compose_root(tmp_path_factory.mktemp("paper"), "paper").curriculum


@pytest.fixture(scope="session")
def uniform_cfg(tmp_path_factory):
    return compose_root(tmp_path_factory.mktemp("uniform"), "uniform").curriculum


@pytest.fixture
def paper_curriculum(paper_cfg):
    """A factory: a fresh paper curriculum on every call."""
    return lambda: curriculum_from_config(paper_cfg)


@pytest.fixture(scope="session")
def all_stages(paper_cfg, uniform_cfg):
    """name -> Stage for the five paper stages and the uniform baseline, from conf/."""
    cur = curriculum_from_config(paper_cfg)
    stages = {s.name: s for s in cur.stages}
    stages["uniform"] = curriculum_from_config(uniform_cfg).stages[0]
    return stages


def load_stage_yaml(name: str):
    return OmegaConf.load(CONF_DIR / "curriculum" / "stage" / f"{name}.yaml")


@pytest.fixture(scope="session")
def paper_table():
    """The paper's numbers: stage -> (p(T), kind -> (vx range, vy range, zero_below))."""
    return PAPER


@pytest.fixture
def compose_cfg(tmp_path):
    """``compose_cfg(curriculum="paper", overrides=[...])`` -> the composed root config."""
    return lambda curriculum="paper", overrides=(): compose_root(tmp_path, curriculum, overrides)
