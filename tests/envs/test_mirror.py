"""The left-right mirror (envs/mirror.py): an involution over every observation and action
entry, and the env equivariant under it (one MuJoCo trajectory from a mirrored state with
mirrored actions is the mirror of the original, on flat ground and on stairs, which are
their own mirror about the robot's sagittal plane)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from envs_sim_helpers import actions, free_joint, joint_addresses, quat_about, quat_mul, set_state
from sparsevis.envs import make_env
from sparsevis.envs import mirror as M
from sparsevis.envs.privileged import PRIVILEGED_DIM
from sparsevis.envs.robot import JOINT_NAMES
from sparsevis.envs.task import PROPRIO_DIM

N_RAYS = 11
TOLERANCE = 1e-5  # float32 observations of a deterministic, symmetric model


def test_each_map_is_an_involution_over_all_its_entries():
    maps = {**M.observation_mirrors(N_RAYS), "action": M.ACTION}
    dims = {"proprio": PROPRIO_DIM, "rays": N_RAYS, "privileged": PRIVILEGED_DIM, "action": len(JOINT_NAMES)}
    assert set(maps) == set(dims)  # a new observation key without a mirror fails here
    for key, mirror in maps.items():
        assert mirror.dim == dims[key], key
        x = torch.randn(5, dims[key])
        assert torch.equal(mirror(mirror(x)), x), key


def test_joints_swap_legs_and_only_abduction_flips():
    mirrored = M.JOINTS(torch.arange(1.0, 13.0))
    names = dict(zip(JOINT_NAMES, mirrored.tolist()))
    for i, name in enumerate(JOINT_NAMES):
        leg, kind = name.split("_")
        source = JOINT_NAMES.index(f"{M.MIRROR_LEG[leg]}_{kind}")
        assert names[name] == (-1 if kind == "HAA" else 1) * (source + 1)


def test_a_bad_map_is_refused():
    with pytest.raises(ValueError, match="permutation"):
        M.MirrorMap((0, 0), (1.0, 1.0))
    with pytest.raises(ValueError, match=r"\+1 or -1"):
        M.MirrorMap((1, 0), (1.0, 0.5))
    with pytest.raises(ValueError, match="last dimension of 3"):
        M.JOINTS(torch.zeros(3))


def _mirrored_pair_trajectory(terrain: str, joints_map: M.MirrorMap, steps: int = 5):
    """Observations of env 0 from a perturbed state and of env 1 from its mirror (with
    ``joints_map`` for the joints and actions), after each of ``steps`` control steps."""
    from sparsevis.envs.factory import default_env_config

    cfg = default_env_config()
    cfg["terrain"] = {**cfg["terrain"], "start_x": [0.8, 0.8]}
    cfg["terrain"]["stairs"] = {**cfg["terrain"]["stairs"], "riser": [0.15, 0.15]}
    cfg["privileged_obs"] = True
    env = make_env(cfg, num_envs=2, terrain=terrain, seed=3, vx=0.5, vy=0.0)
    try:
        env.reset()
        rng = np.random.default_rng(0)
        p0, p1 = (e.physics for e in env.composer_envs)
        q0, _ = free_joint(p0)
        jq, _ = joint_addresses(p0)
        qpos = np.array(p0.data.qpos)
        pos = qpos[q0 : q0 + 3] + [0.3, 0.06, -0.02]  # the fore feet near the first riser
        quat = quat_mul(quat_about("z", 0.2), quat_mul(quat_about("y", -0.08), quat_about("x", 0.05)))
        lin, ang = np.array([0.3, 0.1, -0.05]), np.array([0.2, -0.1, 0.3])
        joints, joint_vel = qpos[jq] + rng.normal(0, 0.1, 12), rng.normal(0, 0.5, 12)

        def mirror(x):
            return joints_map(torch.as_tensor(x, dtype=torch.float64)).numpy()

        set_state(p0, pos, quat, lin, ang, joints, joint_vel)
        set_state(
            p1,
            pos * [1, -1, 1],
            quat * [1, -1, 1, -1],
            lin * [1, -1, 1],
            ang * [-1, 1, -1],
            mirror(joints),
            mirror(joint_vel),
        )
        outs = []
        for _ in range(steps):
            a = rng.normal(0, 0.5, 12)
            outs.append(env.step(actions(2, np.stack([a, mirror(a)])))["next"].clone())
        return outs
    finally:
        env.close()


@pytest.mark.parametrize("terrain", ["flat", "stairs"])
def test_one_step_commutes_with_the_mirror(terrain):
    maps = M.observation_mirrors(N_RAYS)
    outs = _mirrored_pair_trajectory(terrain, M.JOINTS)
    for out in outs:
        for key, mirror in maps.items():
            assert torch.allclose(mirror(out[key][0]), out[key][1], atol=TOLERANCE), key
    proprio = outs[-1]["proprio"][0]
    # The state was off the sagittal plane: entries that flip are non-zero, so the test sees them.
    assert min(abs(float(proprio[i])) for i in (2, 4, 20, 22, 24)) > 1e-3
    if terrain == "stairs":  # the rays see the riser: not the flat ground's fan
        assert float(outs[-1]["rays"][0].min()) < 0.6


def test_a_map_that_misses_the_abduction_sign_is_caught():
    """The equivariance test can fail: mirroring HAA without its sign breaks it."""
    no_flip = M.legs_swapped(3)
    proprio = _mirrored_pair_trajectory("flat", no_flip, steps=1)[0]["proprio"]
    assert not torch.allclose(M.proprio_mirror(no_flip)(proprio[0]), proprio[1], atol=1e-2)
