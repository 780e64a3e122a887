"""The batched TorchRL env: seeding, terrain per episode without recompiling, the fast
stepping path against composer.Environment.step, specs, truncation and divergence."""

from __future__ import annotations

import copy

import mujoco
import numpy as np
import pytest
import torch
from dm_control.rl.control import PhysicsError
from torchrl.envs import TransformedEnv
from torchrl.envs.utils import check_env_specs

from envs_sim_helpers import actions
from sparsevis.envs.factory import make_env
from sparsevis.envs.task import REWARD_TERM_NAMES
from sparsevis.envs.terrain import TERRAIN_KINDS
from sparsevis.transforms import sensor_pipeline


def _assert_td_equal(a, b, where=""):
    assert set(a.keys(True, True)) == set(b.keys(True, True))
    for key in a.keys(True, True):
        torch.testing.assert_close(
            a[key], b[key], rtol=0, atol=0, equal_nan=True, msg=lambda m, k=key: f"{where} {k}: {m}"
        )


def _drive(env, acts, record=None):
    """Steps ``env`` through ``acts`` (T, n, 12) with auto-reset; returns the stacked steps."""
    td = env.reset()
    out = []
    for a in acts:
        td["action"] = torch.as_tensor(a, dtype=torch.float32)
        step, td = env.step_and_maybe_reset(td)
        out.append(step.clone())
        if record is not None:
            record.append(tuple(t.terrain for t in env.tasks))
    return torch.stack(out)


def _step_cfg(env_cfg, start_x=(0.6, 0.7)):
    """Steps whose edge lies within the rays' reach (they span ~0.9 m ahead of the base)."""
    cfg = copy.deepcopy(env_cfg)
    cfg["terrain"]["start_x"] = list(start_x)
    return cfg


# ----------------------------------------------------------------------- seeding


def test_same_seed_same_terrains_and_observations(env_cfg):
    cfg = _step_cfg(env_cfg)
    acts = np.random.default_rng(0).uniform(-1, 1, (45, 2, 12))
    specs_a, specs_b = [], []
    a = make_env(cfg, num_envs=2, seed=7, terrain="step", episode_length_s=0.15)
    b = make_env(cfg, num_envs=2, seed=7, terrain="step", episode_length_s=0.15)
    try:
        ra, rb = _drive(a, acts, specs_a), _drive(b, acts, specs_b)
    finally:
        a.close(), b.close()
    _assert_td_equal(ra, rb, "same seed")
    assert specs_a == specs_b
    # Several episodes, each with its own terrain, and the rays saw the steps.
    assert ra["next", "truncated"].sum() >= 4
    heights = {s[0].params["height"] for s in specs_a}
    assert len(heights) >= 3
    assert not torch.allclose(ra["next", "rays"][:, 0], ra["next", "rays"][:1, 0].expand_as(ra["next", "rays"][:, 0]))


def test_different_seeds_draw_different_terrains_and_commands():
    a = make_env(num_envs=1, seed=7, terrain="step")
    b = make_env(num_envs=1, seed=1007, terrain="step")
    try:
        ta, tb = a.reset(), b.reset()
        assert a.tasks[0].terrain.params["height"] != b.tasks[0].terrain.params["height"]
        assert a.tasks[0].terrain.start_x != b.tasks[0].terrain.start_x
        assert ta["task", "command"][0, 0] != tb["task", "command"][0, 0]
        assert ta["task", "goal_x"][0, 0] != tb["task", "goal_x"][0, 0]
    finally:
        a.close(), b.close()


def test_set_seed_gives_the_episodes_of_the_construction_seed():
    a = make_env(num_envs=2, seed=0, terrain="stairs")
    b = make_env(num_envs=2, seed=55, terrain="stairs")
    try:
        a.reset()
        a.set_seed(55)
        _assert_td_equal(a.reset(), b.reset(), "set_seed")
        assert [t.terrain for t in a.tasks] == [t.terrain for t in b.tasks]
        assert [t.draw for t in a.tasks] == [t.draw for t in b.tasks]
    finally:
        a.close(), b.close()


def test_a_new_terrain_per_episode_never_recompiles_the_model():
    env = make_env(num_envs=1, seed=3, terrain="stairs")
    try:
        env.reset()
        physics = env.composer_envs[0].physics
        model, data = physics.model.ptr, physics.data.ptr
        ngeom = model.ngeom
        box0 = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "terrain_box_0")
        assert box0 >= 0
        risers = set()
        for _ in range(15):
            env.reset()
            physics = env.composer_envs[0].physics
            assert physics.model.ptr is model and physics.data.ptr is data and model.ngeom == ngeom
            spec = env.tasks[0].terrain
            risers.add(spec.params["riser"])
            # The pool box 0 is the spec's first stair step, in the compiled model.
            assert np.asarray(model.geom_pos[box0]) == pytest.approx(spec.boxes[0].center)
            assert np.asarray(model.geom_size[box0]) == pytest.approx(spec.boxes[0].half_size)
        assert len(risers) == 15
    finally:
        env.close()


# ------------------------------------------------------------------------ fast path


# The opt-in terms (legged_gym's, the sinking-base cost, the feet's clearance), so the comparison
# covers the per-foot swing clock the Task carries and its ground queries under the hips and feet
OPT_IN_TERMS = {
    "c_collision": -1.0,
    "collision_bodies": ["LF_SHANK", "RF_SHANK", "LH_SHANK", "RH_SHANK"],
    "c_feet_air_time": 2.0,
    "c_base_height": -20.0,
    "c_hip_height": -20.0,
    "c_feet_stumble": -1.0,
    "c_feet_clearance": -0.5,
}


@pytest.mark.parametrize("opt_in", [False, True], ids=["paper_reward", "opt_in_terms"])
def test_fast_path_equals_composer_environment_step(env_cfg, opt_in):
    """Two identically seeded envs: one stepped by LocomotionEnv._step, the other's composer
    environment by composer.Environment.step (reset by composer's own reset too)."""
    cfg = _step_cfg(env_cfg)
    if opt_in:
        cfg["reward"] = {**cfg["reward"], **OPT_IN_TERMS}
    fast = make_env(cfg, num_envs=1, seed=3, terrain="step", vx=0.5)
    ref = make_env(cfg, num_envs=1, seed=3, terrain="step", vx=0.5)
    seen = {name: False for name in REWARD_TERM_NAMES}
    try:
        td = fast.reset()
        cenv = ref.composer_envs[0]
        ts = cenv.reset()
        assert fast.tasks[0].draw == cenv.task.draw and fast.tasks[0].terrain == cenv.task.terrain
        assert td["proprio"][0].numpy() == pytest.approx(ts.observation["proprio"], abs=1e-6)
        assert td["rays"][0].numpy() == pytest.approx(ts.observation["rays"], abs=1e-6)
        rng = np.random.default_rng(1)
        seq = [rng.uniform(-1, 1, 12) for _ in range(40)] + [np.full(12, 3.0)] * 100
        fell = False
        for k, a in enumerate(seq):
            a = a.astype(np.float32)
            out = fast.step(actions(1, a))["next"]
            ts = cenv.step(a.astype(np.float64))
            where = f"step {k}"
            assert out["proprio"][0].numpy() == pytest.approx(ts.observation["proprio"], abs=1e-6), where
            assert out["rays"][0].numpy() == pytest.approx(ts.observation["rays"], abs=1e-6), where
            assert out["reward"].item() == pytest.approx(ts.reward, abs=1e-6, rel=1e-6), where
            terms = np.array([out["reward_terms", n].item() for n in REWARD_TERM_NAMES])
            assert terms == pytest.approx(cenv.task.last_reward_terms, abs=1e-6, rel=1e-6), where
            seen.update({n: seen[n] or t != 0.0 for n, t in zip(REWARD_TERM_NAMES, terms)})
            pf, pr = fast.composer_envs[0].physics.data, cenv.physics.data
            assert np.asarray(pf.qpos) == pytest.approx(np.asarray(pr.qpos), abs=1e-9), where
            assert np.asarray(pf.qvel) == pytest.approx(np.asarray(pr.qvel), abs=1e-9), where
            assert pf.time == pytest.approx(pr.time, abs=1e-12)
            assert out["done"].item() == ts.last(), where
            assert out["terminated"].item() == (ts.last() and ts.discount == 0.0), where
            assert out["truncated"].item() == (ts.last() and ts.discount == 1.0), where
            if ts.last():
                fell = ts.discount == 0.0
                break
        assert fell and k > 40, "the sequence should end in a fall after the random phase"
        # with the opt-in terms, every term was exercised; a stumble needs a riser face within
        # reach, which this flailing never meets (test_feet_stumble.py walks into one)
        assert all(v for n, v in seen.items() if n != "feet_stumble") == opt_in, seen
    finally:
        fast.close(), ref.close()


LEVELS = {
    "rule": "legged_gym",
    "n_levels": 10,
    "max_init_level": 5,
    "params": {"stairs": {"riser": [0.02, 0.20]}, "step": {"height": [0.02, 0.20]}},
}
CASES = [(kind, n, None) for kind in TERRAIN_KINDS for n in (1, 3)]
CASES += [(kind, n, LEVELS) for kind in ("step", "stairs") for n in (1, 3)]


@pytest.mark.parametrize(
    "terrain, n, levels", CASES, ids=[f"{k}-{n}robots-{'levels' if lv else 'nolevels'}" for k, n, lv in CASES]
)
def test_batched_env_equals_composer_over_episodes_robots_and_terrains(env_cfg, terrain, n, levels):
    """``n`` robots of one batched env (auto-reset by ``step_and_maybe_reset``) against ``n``
    composer environments of an identically seeded twin, each stepped by
    ``composer.Environment.step`` (which resets itself after a last step): the same terrains,
    state, observations, reward terms, success and done flags over at least two episodes per
    robot (0.25 s time limits and random actions that fell some robots earlier). The opt-in
    reward terms and the privileged observation are on, so they are compared too."""
    cfg = _step_cfg(env_cfg)
    cfg["reward"] = {**cfg["reward"], **OPT_IN_TERMS}
    cfg["privileged_obs"] = True
    cfg["terrain_levels"] = copy.deepcopy(levels)
    kw = dict(num_envs=n, seed=5, terrain=terrain, vx=0.5, episode_length_s=0.25)
    fast, ref = make_env(cfg, **kw), make_env(cfg, **kw)
    try:
        td = fast.reset()
        cenvs = ref.composer_envs
        timesteps = [c.reset() for c in cenvs]
        episodes = np.ones(n, dtype=int)
        rng = np.random.default_rng(2)
        for k in range(60):
            for i, c in enumerate(cenvs):
                where = f"step {k}, robot {i}"
                assert fast.tasks[i].terrain == c.task.terrain and fast.tasks[i].draw == c.task.draw, where
                assert fast.tasks[i].terrain_level == c.task.terrain_level, where
                assert td["proprio"][i].numpy() == pytest.approx(timesteps[i].observation["proprio"], abs=1e-6), where
                assert td["rays"][i].numpy() == pytest.approx(timesteps[i].observation["rays"], abs=1e-6), where
                assert td["privileged"][i].numpy() == pytest.approx(timesteps[i].observation["privileged"], abs=1e-6), (
                    where
                )
            a = rng.uniform(-1.5, 1.5, (n, 12)).astype(np.float32)
            td["action"] = torch.as_tensor(a)
            out, td = fast.step_and_maybe_reset(td)
            nxt = out["next"]
            for i, c in enumerate(cenvs):
                ts = c.step(a[i].astype(np.float64))
                where = f"step {k}, robot {i}"
                pf, pr = fast.composer_envs[i].physics.data, c.physics.data
                if not ts.last():  # after a last step the fast env has already reset robot i
                    assert np.asarray(pf.qpos) == pytest.approx(np.asarray(pr.qpos), abs=1e-9), where
                    assert np.asarray(pf.qvel) == pytest.approx(np.asarray(pr.qvel), abs=1e-9), where
                assert nxt["proprio"][i].numpy() == pytest.approx(ts.observation["proprio"], abs=1e-6), where
                assert nxt["rays"][i].numpy() == pytest.approx(ts.observation["rays"], abs=1e-6), where
                assert nxt["privileged"][i].numpy() == pytest.approx(ts.observation["privileged"], abs=1e-6), where
                assert nxt["reward"][i].item() == pytest.approx(ts.reward, abs=1e-6, rel=1e-6), where
                terms = np.array([nxt["reward_terms", name][i].item() for name in REWARD_TERM_NAMES])
                assert terms == pytest.approx(c.task.last_reward_terms, abs=1e-6, rel=1e-6), where
                assert nxt["success"][i].item() == c.task.success, where
                assert nxt["done"][i].item() == ts.last(), where
                assert nxt["terminated"][i].item() == (ts.last() and ts.discount == 0.0), where
                if ts.last():
                    episodes[i] += 1
                    timesteps[i] = c.step(np.zeros(12))  # composer's own reset (the step after a last)
                    assert timesteps[i].first(), where
                else:
                    timesteps[i] = ts
        assert (episodes >= 3).all(), episodes  # every robot started at least two more episodes
    finally:
        fast.close(), ref.close()


# -------------------------------------------------------------------------- specs


@pytest.fixture(scope="module")
def env2():
    e = make_env(num_envs=2, seed=11, terrain="stairs")
    yield e
    e.close()


def test_check_env_specs_of_the_batched_env(env2):
    check_env_specs(env2)
    assert env2.batch_size == torch.Size([2])
    assert env2.observation_spec["rays"].shape == (2, 11)
    assert env2.observation_spec["proprio"].shape == (2, 37)
    assert env2.action_spec.shape == (2, 12)


@pytest.mark.parametrize("sensor", [None, {"noise": {"std": 0.03}, "ablation": {"rays": [8, 9, 10, 11]}}])
def test_check_env_specs_with_the_sensor_pipeline(env2, sensor):
    env = TransformedEnv(env2, sensor_pipeline(sensor))
    check_env_specs(env)
    rays = env.rollout(5)["next", "rays"]
    assert rays.min() >= 0.1 and rays.max() <= 8.0  # the 0.1-8 m range of the paper's camera
    spec = env.observation_spec["rays"]
    assert float(spec.space.low.min()) == pytest.approx(0.1) and float(spec.space.high.max()) == pytest.approx(8.0)


# --------------------------------------------------------------------- truncation


@pytest.mark.parametrize(
    "length, n_steps",
    [
        (0.2, 20),
        (8.0, 800),  # the paper's episodes
        (1.0, 100),  # 400 x 0.0025 s sums to 0.99999999999999 s: counted in control steps
    ],
)
def test_time_limit_truncates_after_length_over_control_dt_steps(length, n_steps):
    env = make_env(num_envs=1, seed=0, vx=0.0, episode_length_s=length)
    try:
        env.reset()
        zero = actions(1, 0.0)
        for k in range(1, n_steps + 1):
            out = env.step(zero)["next"]
            if k < n_steps:
                assert not out["done"].item(), f"episode ended at step {k} of {n_steps}"
        assert out["truncated"].item() and not out["terminated"].item() and out["done"].item()
    finally:
        env.close()


@pytest.mark.parametrize(
    "length, n_steps",
    [
        (0.2, 20),
        (1.0, 100),
    ],
)
def test_composer_reports_the_same_time_limit_as_last_with_discount_one(length, n_steps):
    env = make_env(num_envs=1, seed=0, vx=0.0, episode_length_s=length)
    try:
        cenv = env.composer_envs[0]
        cenv.reset()
        for k in range(1, n_steps + 1):
            ts = cenv.step(np.zeros(12))
            if k < n_steps:
                assert not ts.last(), f"composer episode ended at step {k} of {n_steps}"
        assert ts.last() and ts.discount == 1.0
    finally:
        env.close()


# --------------------------------------------------------------------- divergence


def test_a_diverged_sub_environment_ends_alone_and_restarts(env_cfg):
    env = make_env(num_envs=3, seed=5)
    ref = make_env(num_envs=3, seed=5)  # the same batch, left alone
    try:
        td, td_ref = env.reset(), ref.reset()
        rng = np.random.default_rng(2)
        for _ in range(3):
            a = rng.uniform(-0.3, 0.3, (3, 12))
            td["action"] = td_ref["action"] = torch.as_tensor(a, dtype=torch.float32)
            _, td = env.step_and_maybe_reset(td)
            _, td_ref = ref.step_and_maybe_reset(td_ref)
        env.composer_envs[1].physics.data.qvel[:] = np.nan
        a = torch.as_tensor(rng.uniform(-0.3, 0.3, (3, 12)), dtype=torch.float32)
        td["action"] = td_ref["action"] = a
        step, td = env.step_and_maybe_reset(td)
        step_ref, td_ref = ref.step_and_maybe_reset(td_ref)
        nxt = step["next"]
        assert nxt["terminated"][:, 0].tolist() == [False, True, False]
        assert nxt["done"][:, 0].tolist() == [False, True, False]
        assert nxt["truncated"][:, 0].tolist() == [False, False, False]
        assert nxt["diverged"][:, 0].tolist() == [False, True, False]
        assert torch.isfinite(nxt["proprio"]).all() and torch.isfinite(nxt["rays"]).all()
        assert (nxt["proprio"][1] == 0).all() and (nxt["rays"][1] == 0).all()
        assert nxt["reward"][1].item() == 0.0
        # The others went on exactly as they would have without the diverged neighbour.
        for key in ("proprio", "rays", "reward", "done", "base_pos"):
            torch.testing.assert_close(nxt[key][[0, 2]], step_ref["next", key][[0, 2]], rtol=0, atol=0)
        # step_and_maybe_reset restarted sub-env 1 only.
        assert td["proprio"][1, 0].item() == pytest.approx(env_cfg["spawn_height"])
        assert not td["diverged"].any()
        torch.testing.assert_close(td["proprio"][[0, 2]], td_ref["proprio"][[0, 2]], rtol=0, atol=0)
        heights = []
        for _ in range(30):
            td["action"] = torch.zeros(3, 12)
            step, td = env.step_and_maybe_reset(td)
            nxt = step["next"]
            assert not nxt["done"].any() and not nxt["diverged"].any()
            assert torch.isfinite(nxt["proprio"]).all() and torch.isfinite(nxt["rays"]).all()
            heights.append(nxt["proprio"][1, 0].item())
        assert 0.40 <= min(heights) and max(heights) <= 0.52  # it stands again
        theta = np.radians(np.arange(11) * 6.0)
        z = nxt["proprio"][1, 0].item()
        assert nxt["rays"][1].numpy() == pytest.approx((z + 0.05) / np.cos(theta), abs=0.02)
    finally:
        env.close(), ref.close()


def test_a_nan_action_is_a_diverged_step_as_in_composer():
    env = make_env(num_envs=2, seed=5)
    try:
        bad = np.zeros(12)
        bad[0] = np.nan
        cenv = env.composer_envs[0]
        cenv.reset()
        with pytest.raises(PhysicsError, match="BADCTRL"):
            cenv.step(bad)  # the reference: composer flags the invalid state
        env.reset()
        out = env.step(actions(2, np.stack([np.zeros(12), bad])))["next"]
        assert out["diverged"][:, 0].tolist() == [False, True]
        assert out["terminated"][:, 0].tolist() == [False, True]
    finally:
        env.close()


def test_a_reset_mask_restarts_only_the_masked_sub_environments(env2, env_cfg):
    env2.reset()
    for _ in range(5):
        last = env2.step(actions(2, 0.2))["next"]
    before = [np.array(e.physics.data.qpos) for e in env2.composer_envs]
    times = [e.physics.data.time for e in env2.composer_envs]
    # torchrl's convention: the current td with a "_reset" mask (entries not reset are kept
    # from it; keys it lacks would be zero-padded by EnvBase.reset itself).
    td_in = last.clone()
    td_in["_reset"] = torch.tensor([[False], [True]])
    td = env2.reset(td_in)
    p0, p1 = env2.composer_envs[0].physics.data, env2.composer_envs[1].physics.data
    assert p0.time == times[0] and np.array_equal(p0.qpos, before[0])  # untouched
    assert p1.time == 0.0 and not np.array_equal(p1.qpos, before[1])
    assert td["proprio"][1, 0].item() == pytest.approx(env_cfg["spawn_height"])
    assert td["proprio"][1, 7:19].numpy() == pytest.approx(env_cfg["robot"]["nominal_pose"], abs=1e-6)
    torch.testing.assert_close(td["proprio"][0], last["proprio"][0], rtol=0, atol=0)
    assert td["proprio"][0, 0].item() == pytest.approx(before[0][2], abs=1e-6)
    assert not td["done"].any()
    # and the restarted one steps on from its new episode
    out = env2.step(td.set("action", torch.zeros(2, 12)))["next"]
    assert not out["done"].any() and p1.time == pytest.approx(0.01)
