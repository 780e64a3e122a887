"""``python -m sparsevis.train``: composing overrides, refusing bad ones before any env is
built, the command line itself and Hydra multirun.

Config checks run in-process (``compose`` + ``check_config`` / ``train`` with env building
patched to fail); two subprocesses cover the real command line.
"""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf

from _config_leaves import FINITE, number_leaves, with_leaf
from _train_util import FRAMES_PER_ITER, read_log, tiny_cfg
from sparsevis.config import compose, to_container
from sparsevis.training.checks import check_config
from sparsevis.training.loop import train
from sparsevis.training.train_log import LOG_COLUMNS

REPO = Path(__file__).resolve().parents[2]


def _cli(*args: str, timeout: float = 120, without: tuple[str, ...] = ()) -> subprocess.CompletedProcess:
    env = {k: v for k, v in dict(os.environ, HYDRA_FULL_ERROR="0").items() if k not in without}
    return subprocess.run(
        [sys.executable, "-m", "sparsevis.train", *args],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


# --------------------------------------------------------------------------- composing
def test_overrides_change_the_composed_config():
    cfg = to_container(compose("train", ["env.num_envs=32", "algo.lr=1e-4", "curriculum=uniform", "seed=3"]))
    assert cfg["env"]["num_envs"] == 32
    assert cfg["algo"]["lr"] == pytest.approx(1e-4)
    assert cfg["seed"] == 3
    assert cfg["curriculum"]["order"] == ["uniform"]
    assert list(cfg["curriculum"]["stages"]) == ["uniform"]
    assert cfg["curriculum"]["stages"]["uniform"]["end_on_noise"] is False
    check_config(cfg)  # a valid config


def test_defaults_are_table2():
    cfg = to_container(compose("train"))
    algo = cfg["algo"]
    assert (algo["gamma"], algo["lmbda"], algo["clip_epsilon"], algo["lr"]) == (0.996, 0.95, 0.2, 2.0e-4)
    assert (algo["critic_coeff"], algo["entropy_coeff"]) == (0.5, 0.01)
    assert (algo["epochs"], algo["minibatches"], algo["max_grad_norm"]) == (4, 4, 0.5)
    assert cfg["policy"]["hidden"] == [128, 256, 128] and cfg["policy"]["min_std"] == 0.2
    assert cfg["policy"]["obs_keys"] == ["proprio", "rays"]
    assert cfg["curriculum"]["min_policy_noise"] == 0.2
    assert cfg["curriculum"]["order"] == ["warmup", "alpha", "beta", "gamma", "delta"]
    assert cfg["env"]["num_envs"] == 100  # Sec. II-C-3: 100 parallel environments


def test_policy_group_override():
    cfg = to_container(compose("train", ["policy=blind"]))
    assert cfg["policy"]["name"] == "blind" and cfg["policy"]["obs_keys"] == ["proprio"]
    check_config(cfg)


def test_a_typo_key_is_refused_by_hydra_naming_it():
    with pytest.raises(ConfigCompositionException, match="lrr"):
        compose("train", ["algo.lrr=1"])


@pytest.mark.parametrize(
    "override,message",
    [
        ("algo.lr=-1", "algo.lr=-1.0 must be > 0"),
        ("algo.gamma=1.5", "algo.gamma=1.5 must be in (0, 1]"),
        ("algo.epochs=0", "algo.epochs=0 must be an integer >= 1"),
        ("env.num_envs=0", "env.num_envs=0 must be an integer >= 1"),
        ("logger.backend=mlflow", "logger.backend='mlflow' must be one of ['csv', 'tensorboard', 'wandb']"),
    ],
)
def test_a_value_outside_its_fields_range_is_refused_at_composition(override, message):
    """A field's own range is its schema's rule (sparsevis/schema/rules.py): refused when the
    command line is composed, before train() is even called."""
    with pytest.raises(ValueError) as err:
        tiny_cfg(override)
    assert str(err.value) == message


# Relations between fields (RELATIONS of sparsevis/schema/train.py and env.py): refused when
# the command line is composed too, naming every key with its value.
RELATION_ROWS = [
    ("algo.minibatches", 3, "env.num_envs * algo.rollout_steps = 16 is not divisible by algo.minibatches=3"),
    ("collector.workers", 3, "env.num_envs=2 must be divisible by collector.workers=3"),  # 2 envs in 3
    ("env.control_dt", 0.011, "env.control_dt=0.011 must be a multiple of env.physics_dt=0.0025"),
    ("env.runaway.min_height", 30.0, "env.runaway.min_height=30.0 must be below env.runaway.max_height=20.0"),
    ("collector.workers", 0, "collector.workers=0 must be 'auto' or an integer >= 1"),
    ("device", "gpu", "device='gpu'; allowed: cpu, cuda, cuda:N"),
]

EVALUATION_POLICY = (
    "policy='checkpoint' is an evaluation policy; train one of conf/policy's networks: perceptual, blind"
)


@pytest.mark.parametrize("key, value, message", RELATION_ROWS, ids=[r[0] for r in RELATION_ROWS])
def test_a_relation_between_fields_is_refused_at_composition(key, value, message):
    with pytest.raises(ValueError) as err:
        tiny_cfg(f"{key}={value}")
    assert str(err.value) == message


def _edited(key: str, value) -> dict:
    """The tiny config with ``key`` (dotted) set after composition: a saved or hand-made config."""
    cfg = tiny_cfg()
    *parents, leaf = key.split(".")
    node = cfg
    for part in parents:
        node = node[part]
    node[leaf] = value
    return cfg


@pytest.mark.parametrize(
    "cfg,match",
    [
        *[((key, value), f"^{re.escape(message)}$") for key, value, message in RELATION_ROWS],
        (("env.task.terrain", "lava"), r"^env\.task\.terrain='lava' must be one of \['flat', "),
        ("curriculum.start=omega", "omega"),
        ("transforms.clip.low=9", "low=9"),  # above high = 8 m
        (("policy", {"kind": "checkpoint"}), f"^{re.escape(EVALUATION_POLICY)}$"),
    ],
)
def test_bad_values_are_refused_before_any_env_is_built(cfg, match, tmp_path, no_env):
    cfg = _edited(*cfg) if isinstance(cfg, tuple) else tiny_cfg(cfg)
    with pytest.raises(ValueError, match=match):
        check_config(cfg)
    with pytest.raises(ValueError, match=match):
        train(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists()  # nothing written either


# Issue 15's list: each was accepted and ended in NaN losses, a run that never stops, diverged
# physics with exit 0, or NaN rewards. One rule refuses them (sparsevis.schema.check_finite).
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
def test_a_non_finite_value_is_refused_naming_key_value_and_what_is_allowed(override, tmp_path, no_env):
    message = f"{override} {FINITE}"
    with pytest.raises(ValueError) as err:  # refused at composition (sparsevis.config.compose)
        tiny_cfg(override)
    assert str(err.value) == message
    key, value = override.split("=")
    cfg = with_leaf(tiny_cfg(), key, float(value))  # and in a plain config (what @hydra.main hands train)
    with pytest.raises(ValueError) as err:
        check_config(cfg)
    assert str(err.value) == message
    with pytest.raises(ValueError) as err:
        train(cfg, tmp_path / "run")
    assert str(err.value) == message
    assert not (tmp_path / "run").exists()  # nothing written either


@pytest.mark.parametrize("bad", [math.inf, -math.inf, math.nan], ids=["inf", "-inf", "nan"])
def test_every_number_of_the_training_config_refuses_inf_and_nan(bad, no_env):
    """Any int or float of the composed config (env, transforms, algo, policy, curriculum,
    the run's own keys), set to inf or nan, is refused by check_config naming it."""
    cfg = tiny_cfg()
    paths = list(number_leaves(cfg))
    assert {
        "algo.lr",
        "env.robot.kp",
        "env.terrain.step.height[0]",
        "curriculum.min_policy_noise",
        "transforms.clip.high",
        "checkpoint_every",
    } <= set(paths)
    for path in paths:
        with pytest.raises(ValueError) as err:
            check_config(with_leaf(cfg, path, bad))
        assert str(err.value) == f"{path}={bad!r} {FINITE}"


def test_an_unknown_stage_is_refused_naming_it(tmp_path, no_env):
    cfg = tiny_cfg()
    cfg["stage"] = "omega"  # what stage=omega sets
    with pytest.raises(ValueError, match="omega"):
        check_config(cfg)
    with pytest.raises(ValueError, match="omega"):
        train(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_an_evaluation_policy_is_refused_at_composition():
    with pytest.raises(ValueError) as err:
        tiny_cfg("policy=checkpoint")
    assert str(err.value) == EVALUATION_POLICY


def test_bad_policy_values_are_refused_at_composition_and_by_check_config(no_env):
    # NetworkPolicyConfig's relation (sparsevis/schema/policy.py), at compose and in a plain config
    message = "policy.min_std=2.0 must be <= policy.init_std=1.0"
    with pytest.raises(ValueError) as err:
        tiny_cfg("policy.min_std=2.0")
    assert str(err.value) == message
    with pytest.raises(ValueError) as err:
        check_config(with_leaf(tiny_cfg(), "policy.min_std", 2.0))
    assert str(err.value) == message


def test_bad_policy_values_are_refused_before_any_env_is_built(tmp_path, no_env):
    for override, match in (("policy.min_std=2.0", "min_std"), ("policy.obs_keys=[proprio,depth]", "depth")):
        with pytest.raises(ValueError, match=match):
            train(tiny_cfg(override), tmp_path / override.split("=")[0])


def test_a_missing_init_from_is_refused(tmp_path, no_env):
    cfg = tiny_cfg(f"init_from={tmp_path / 'no_such_policy.pt'}")
    with pytest.raises(FileNotFoundError, match="init_from"):
        check_config(cfg)
    with pytest.raises(FileNotFoundError, match="init_from"):
        train(cfg, tmp_path / "run")
    assert not (tmp_path / "run").exists()


# --------------------------------------------------------------------------- command line
def test_cli_typo_exits_nonzero_naming_the_key(tmp_path):
    run_dir = tmp_path / "run"
    proc = _cli("algo.lrr=1", f"run_dir={run_dir}", timeout=90)
    assert proc.returncode != 0
    assert "lrr" in proc.stderr
    assert not run_dir.exists()


def test_cli_resume_continues_the_run_in_its_own_directory(smoke_run, copy_run, tmp_path):
    """``resume=<dir>`` makes <dir> the Hydra run directory (not a new runs/<date>)."""
    from _train_util import TINY

    run_dir = copy_run(smoke_run[0])
    proc = _cli(
        *TINY,
        f"total_frames={3 * FRAMES_PER_ITER}",
        f"resume={run_dir}",
        f"run_dir={tmp_path / 'not_this_one'}",
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    _, rows = read_log(run_dir)
    assert [int(r["iteration"]) for r in rows] == [1, 2, 3]
    assert not (tmp_path / "not_this_one").exists()
    assert f"reached its budget at {3 * FRAMES_PER_ITER} frames" in proc.stderr  # said, with how to go on
    assert f"resume={run_dir} and a larger total_frames" in proc.stderr


def test_cli_trains_with_no_gl_backend_and_no_display_warning(tmp_path):
    """Training renders nothing: without MUJOCO_GL (and DISPLAY) it picks no GL backend, so
    no GLFW warning about a missing display reaches the user's log."""
    from _train_util import TINY

    proc = _cli(
        *TINY,
        "total_frames=16",
        f"run_dir={tmp_path / 'run'}",
        timeout=120,
        without=("MUJOCO_GL", "DISPLAY", "PYOPENGL_PLATFORM"),
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "GLFW" not in proc.stderr and "DISPLAY" not in proc.stderr, proc.stderr[-2000:]
    assert (tmp_path / "run" / "checkpoints" / "last.pt").is_file()


def test_cli_multirun_runs_one_job_per_seed(tmp_path):
    sweep = tmp_path / "sweep"
    proc = _cli(
        "-m",
        "seed=0,1",
        "env.num_envs=2",
        "algo.rollout_steps=4",
        "algo.minibatches=1",
        "collector.workers=1",
        "total_frames=8",
        "progress=false",
        "env.episode_length_s=0.05",
        f"run_dir={sweep}",  # the sweep's root: each job below it (issue 31)
        timeout=240,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    for job, seed in ((0, 0), (1, 1)):
        job_dir = sweep / str(job)
        header, rows = read_log(job_dir)
        assert header == list(LOG_COLUMNS)
        assert [(int(r["iteration"]), int(r["frames"])) for r in rows] == [(1, 8)]
        assert (job_dir / "checkpoints" / "last.pt").is_file()
        assert OmegaConf.load(job_dir / "config.yaml").seed == seed
    # different seeds, different runs
    a, b = read_log(sweep / "0")[1][0], read_log(sweep / "1")[1][0]
    assert a["value_loss"] != b["value_loss"]


def test_help_is_a_page_of_usage_and_the_groups_a_user_may_name():
    proc = _cli("--help")
    assert proc.returncode == 0
    lines = proc.stdout.splitlines()
    assert len(lines) < 60 and lines[0].startswith("usage: python -m sparsevis.train")
    assert "  algo: ppo, ppo_gpu" in lines and "  experiment: stairs" in lines
    assert "schema" not in proc.stdout.split("Config groups")[1]  # the schemas are no options
