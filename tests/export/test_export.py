"""The exported graphs are the policy: ONNX (onnxruntime) and TorchScript (torch.jit.load)
give ``policy.act``'s actions on real rollout observations, and the ONNX graph alone walks."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest
import torch
from torchrl.envs import TransformedEnv

import sparsevis
from sparsevis.envs import make_env
from sparsevis.envs.robot import JOINT_NAMES
from sparsevis.envs.task import PROPRIO_DIM
from sparsevis.export import PROPRIO_FIELDS, export, read_metadata
from sparsevis.transforms import sensor_pipeline

from _extras import need

POLICY = "anymal_b_delta"


def flat_env(policy, num_envs=2, seed=7, episode_length_s=5.0):
    cfg = dict(policy.env_cfg)
    cfg.update(num_envs=num_envs, episode_length_s=episode_length_s)
    cfg["task"] = {**cfg["task"], "terrain": "flat", "vx": [0.5, 0.5], "vy": [0.0, 0.0], "zero_below": 0.0}
    return TransformedEnv(make_env(cfg, seed=seed), sensor_pipeline(policy.transforms_cfg))


@pytest.fixture(scope="module")
def policy():
    return sparsevis.load_policy(POLICY)


@pytest.fixture(scope="module")
def rollout_obs(policy):
    """Observations and the policy's actions along 150 steps of 2 robots on a step terrain
    (rays that see an obstacle), plus a rollout's first observation with raw (+inf) rays."""
    cfg = dict(policy.env_cfg)
    cfg.update(num_envs=2, episode_length_s=5.0)
    cfg["task"] = {**cfg["task"], "terrain": "step", "vx": [0.6, 0.6], "vy": [0.0, 0.0]}
    env = TransformedEnv(make_env(cfg, seed=3), sensor_pipeline(policy.transforms_cfg))
    td = env.reset()
    obs, actions = [], []
    for _ in range(150):
        td = policy.act(td)
        obs.append(torch.cat([td["proprio"], td["rays"]], -1))
        actions.append(td["action"].clone())
        td = env.step(td)["next"]
    return torch.cat(obs), torch.cat(actions)


@pytest.fixture(scope="module")
def exported(policy, tmp_path_factory):
    need("onnxruntime")
    out = tmp_path_factory.mktemp("export")
    return {
        fmt: export(POLICY, fmt, out / f"policy.{'onnx' if fmt == 'onnx' else 'pt'}") for fmt in ("onnx", "torchscript")
    }


def test_rollout_covers_varied_observations(rollout_obs):
    obs, _ = rollout_obs
    rays = obs[:, PROPRIO_DIM:]
    assert obs.shape == (300, PROPRIO_DIM + 11) and rays.min() >= 0.1 and rays.max() <= 8.0
    assert float(rays.std(0).min()) > 0  # every ray varies along the rollout


def test_onnxruntime_gives_the_policy_actions(exported, rollout_obs):
    ort = need("onnxruntime")
    obs, actions = rollout_obs
    session = ort.InferenceSession(str(exported["onnx"]), providers=["CPUExecutionProvider"])
    assert [i.name for i in session.get_inputs()] == ["obs"]
    assert [o.name for o in session.get_outputs()] == ["action"]
    out = session.run(["action"], {"obs": obs.numpy()})[0]
    np.testing.assert_allclose(out, actions.numpy(), atol=1e-5, rtol=0)
    one = session.run(["action"], {"obs": obs[:1].numpy()})[0]  # the batch is dynamic
    np.testing.assert_allclose(one, actions[:1].numpy(), atol=1e-5, rtol=0)


def test_torchscript_gives_the_policy_actions(exported, rollout_obs):
    obs, actions = rollout_obs
    module = torch.jit.load(str(exported["torchscript"]))
    with torch.no_grad():
        torch.testing.assert_close(module(obs), actions, atol=1e-5, rtol=0)


def test_the_graph_clamps_raw_rays(exported, rollout_obs):
    ort = need("onnxruntime")
    obs, _ = rollout_obs
    session = ort.InferenceSession(str(exported["onnx"]), providers=["CPUExecutionProvider"])
    raw = obs[:4].clone()
    raw[:, PROPRIO_DIM:] = float("inf")  # "no hit", as the env reports it before RayClip
    clipped = raw.clone()
    clipped[:, PROPRIO_DIM:] = 8.0
    np.testing.assert_array_equal(
        session.run(None, {"obs": raw.numpy()})[0], session.run(None, {"obs": clipped.numpy()})[0]
    )


def test_metadata_documents_the_layout(exported, policy):
    for path in exported.values():
        meta = read_metadata(path)
        assert meta["policy"] == POLICY and meta["input"]["shape"] == ["batch", PROPRIO_DIM + 11]
        proprio, rays = meta["input"]["layout"]
        assert (proprio["start"], proprio["stop"]) == (0, PROPRIO_DIM) and len(proprio["fields"]) == PROPRIO_DIM
        assert (rays["start"], rays["stop"], rays["clip"], rays["unit"]) == (
            PROPRIO_DIM,
            PROPRIO_DIM + 11,
            [0.1, 8.0],
            "m",
        )
        out = meta["output"]
        assert out["joint_names"] == list(JOINT_NAMES) and out["action_scale"] == 0.3
        assert out["nominal_pose"] == policy.env_cfg["robot"]["nominal_pose"]
        assert meta["provenance"]["stage"] == "delta"
    assert len(PROPRIO_FIELDS) == PROPRIO_DIM == len(set(PROPRIO_FIELDS))


def test_a_rollout_driven_by_the_onnx_graph_alone_walks_like_the_policy(exported, policy):
    ort = need("onnxruntime")
    session = ort.InferenceSession(str(exported["onnx"]), providers=["CPUExecutionProvider"])

    def walk(act):
        env = flat_env(policy)
        td = env.reset()
        x0, fell = td["base_pos"][:, 0].clone(), torch.zeros(2, dtype=torch.bool)
        for _ in range(500):  # 5 s at 100 Hz, 0.5 m/s forward
            td = env.step(act(td))["next"]
            fell |= td["terminated"].squeeze(-1)
        return fell, td["base_pos"][:, 0] - x0

    def onnx_act(td):
        obs = torch.cat([td["proprio"], td["rays"]], -1).numpy()
        return td.set("action", torch.from_numpy(session.run(["action"], {"obs": obs})[0]))

    fell_onnx, dist_onnx = walk(onnx_act)
    fell_ref, dist_ref = walk(policy.act)
    assert not fell_onnx.any() and not fell_ref.any()
    assert (dist_onnx >= 2.0).all(), f"the ONNX policy walked only {dist_onnx.tolist()} m in 5 s"
    torch.testing.assert_close(dist_onnx, dist_ref, atol=0.1, rtol=0)


def test_cli_writes_the_file_and_refuses_bad_input(tmp_path):
    need("onnxruntime")
    out = tmp_path / "p.onnx"
    run = [sys.executable, "-m", "sparsevis.export", POLICY, "--format", "onnx", "--out", str(out)]
    headless = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "PYOPENGL_PLATFORM")}
    done = subprocess.run(run, capture_output=True, text=True, timeout=300, env=headless)
    assert done.returncode == 0, done.stderr
    assert out.is_file() and "obs ['batch', 48] -> action ['batch', 12]" in done.stdout
    assert "GLFW" not in done.stderr and "DISPLAY" not in done.stderr, done.stderr  # no GL backend: no warning
    again = subprocess.run(run, capture_output=True, text=True, timeout=300)  # no silent overwrite
    assert again.returncode == 2 and "exists" in again.stderr
    bad = subprocess.run(
        [
            sys.executable,
            "-m",
            "sparsevis.export",
            "no_such_policy",
            "--format",
            "onnx",
            "--out",
            str(tmp_path / "q.onnx"),
        ],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert bad.returncode == 2 and "no_such_policy" in bad.stderr and "anymal_b_delta" in bad.stderr


def test_a_format_or_a_policy_it_cannot_export_is_refused(tmp_path):
    from types import SimpleNamespace

    from sparsevis.export import deployed_module

    with pytest.raises(ValueError, match=r"export\.fmt='tflite' must be one of \['onnx', 'torchscript'\]"):
        export(POLICY, "tflite", tmp_path / "p.tflite")  # refused before the policy is loaded
    blind_to_proprio = SimpleNamespace(path="p.pt", obs_keys=["rays"])
    with pytest.raises(ValueError, match=r"policy 'p\.pt'\.obs_keys=\['rays'\] must be one of \[\['proprio', 'rays'\]"):
        deployed_module(blind_to_proprio)
