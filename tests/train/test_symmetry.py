"""``algo.symmetry`` (training/symmetry.py): the mirrored minibatch shares what rsl_rl shares,
the mirror loss pulls the actor towards equivariance, and a run logs it; ``fork_from=``
branches a run from another's last.pt with its whole training state."""

from __future__ import annotations

from dataclasses import asdict

import pytest
import torch

from _train_util import FRAMES_PER_ITER, finite, load_ckpt, read_log, tiny_cfg, tiny_settings
from sparsevis.config import compose
from sparsevis.schema import PPOConfig, typed
from sparsevis.envs.mirror import ACTION, PROPRIO
from sparsevis.training.factories import make_learner
from sparsevis.training.loop import train
from sparsevis.training.symmetry import Symmetry, make_symmetry
from sparsevis.training.update import ppo_update

LEVELS = ("+terrain_levels=legged_gym", "env.terrain_levels.max_init_level=9", "stage=delta")


def _batch(n: int = 6):
    from tensordict import TensorDict

    return TensorDict(
        proprio=torch.randn(n, 37),
        rays=torch.rand(n, 11),
        action=torch.randn(n, 12),
        advantage=torch.randn(n, 1),
        value_target=torch.randn(n, 1),
        action_log_prob=torch.randn(n),
        batch_size=[n],
    )


def test_the_mirror_half_mirrors_observations_and_actions_and_shares_the_rest():
    mb = _batch()
    out = Symmetry(["proprio", "rays"], 11, "augment", 1.0).augmented(mb)
    assert out.shape == (12,)
    assert torch.equal(out[:6].to_dict()["proprio"], mb["proprio"])
    assert torch.equal(out[6:]["proprio"], PROPRIO(mb["proprio"]))
    assert torch.equal(out[6:]["action"], ACTION(mb["action"]))
    assert torch.equal(out[6:]["rays"], mb["rays"])  # the fan lies in the mirror plane
    for key in ("advantage", "value_target", "action_log_prob"):
        assert torch.equal(out[6:][key], mb[key]), key


def test_the_mode_and_the_observation_keys_are_checked():
    algo = tiny_cfg()["algo"]
    assert make_symmetry(typed(PPOConfig, {**algo, "symmetry": "none"}, "algo"), ["proprio"], 11) is None
    saved = {k: v for k, v in algo.items() if not k.startswith("symmetry")}  # configs saved before the keys
    assert make_symmetry(typed(PPOConfig, saved, "algo"), ["proprio"], 11) is None
    with pytest.raises(ValueError, match="no mirror for observation keys \\['heights'\\]"):
        Symmetry(["proprio", "heights"], 11, "augment", 1.0)
    with pytest.raises(ValueError, match="algo.symmetry='none'"):
        Symmetry(["proprio"], 11, "none", 1.0)
    with pytest.raises(Exception, match="augment_and_loss"):  # the schema's choices, at composition
        compose("train", ["algo.symmetry=mirror"])


def test_the_mirror_loss_is_its_definition_and_training_on_it_lowers_it():
    cfg = tiny_settings("algo.symmetry=augment_and_loss", "algo.symmetry_coeff=2.0")
    actor, *_ = make_learner(cfg, None)
    with torch.no_grad():  # a random actor is far from equivariant
        for p in actor.parameters():
            p.add_(0.3 * torch.randn_like(p))
    sym = make_symmetry(cfg.algo, ["proprio", "rays"], 11)
    aug = sym.augmented(_batch(64))
    mean = actor(aug.select("proprio", "rays").clone())["loc"]
    expected = 2.0 * torch.mean((mean[64:] - ACTION(mean[:64])) ** 2)
    assert sym.loss(actor, aug).item() == pytest.approx(expected.item(), rel=1e-5)
    optim = torch.optim.Adam(actor.parameters(), lr=1e-3)
    first = sym.loss(actor, aug).item()
    for _ in range(50):
        optim.zero_grad()
        sym.loss(actor, aug).backward()
        optim.step()
    assert sym.loss(actor, aug).item() < 0.5 * first
    assert Symmetry(["proprio", "rays"], 11, "augment", 1.0).loss(actor, aug).item() == 0.0


def test_the_update_steps_on_twice_the_minibatch(monkeypatch):
    cfg = tiny_settings("algo.symmetry=augment")
    actor, critic, norm, loss, gae, optim = make_learner(cfg, None)
    from sparsevis.training.factories import make_collector
    from sparsevis.curriculum import curriculum_from_config

    collector = make_collector(cfg, actor, curriculum_from_config(asdict(cfg.curriculum)).current_sampler(), seed=0)
    try:
        batch = next(iter(collector))
    finally:
        collector.shutdown()
    sizes = []
    real = loss.forward
    monkeypatch.setattr(loss, "forward", lambda td: sizes.append(td.shape[0]) or real(td))
    sym = make_symmetry(cfg.algo, ["proprio", "rays"], 11)
    out = ppo_update(batch, loss, gae, optim, cfg.algo, cfg.policy.min_std, actor, symmetry=sym)
    mb = FRAMES_PER_ITER // cfg.algo.minibatches
    assert sizes == [2 * mb] * (cfg.algo.epochs * cfg.algo.minibatches)
    assert out["loss_symmetry"] == 0.0


def test_a_run_with_the_mirror_loss_logs_it(tmp_path):
    train(tiny_cfg("algo.symmetry=augment_and_loss", f"total_frames={2 * FRAMES_PER_ITER}"), tmp_path / "run")
    header, rows = read_log(tmp_path / "run")
    assert "symmetry_loss" in header
    assert all(finite(r["symmetry_loss"]) and float(r["symmetry_loss"]) > 0 for r in rows)


# ------------------------------------------------------------------------------ fork_from


@pytest.fixture(scope="module")
def source_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("fork") / "source"
    train(tiny_cfg(*LEVELS, f"total_frames={2 * FRAMES_PER_ITER}"), run_dir)
    return run_dir


def test_a_fork_starts_from_the_sources_whole_state_under_its_own_config(source_run, tmp_path, capture_updates):
    saved = load_ckpt(source_run / "checkpoints" / "last.pt")
    fork = tmp_path / "fork"
    cfg = tiny_cfg(*LEVELS, "algo.symmetry=augment", f"fork_from={source_run}", f"total_frames={3 * FRAMES_PER_ITER}")
    counters = train(cfg, fork)
    assert counters["frames"] == 3 * FRAMES_PER_ITER  # the source's 2 iterations, then one
    first = capture_updates[0]
    for key, value in saved["policy"]["actor"].items():
        assert torch.equal(first["actor"][key], value), key
    assert first["optim"]["state"].keys() == saved["optimizer"]["state"].keys()
    assert torch.equal(first["batch"]["task", "levels"][:, 0], torch.tensor(saved["terrain_levels"]["levels"]))
    header, rows = read_log(fork)
    assert [int(r["iteration"]) for r in rows] == [3]
    assert load_ckpt(fork / "checkpoints" / "last.pt")["config"]["algo"]["symmetry"] == "augment"
    assert load_ckpt(source_run / "checkpoints" / "last.pt")["counters"] == saved["counters"]  # untouched


def test_a_bad_fork_is_refused_before_any_work(source_run, tmp_path, no_env):
    with pytest.raises(FileNotFoundError, match="fork_from=.*no training checkpoint"):
        train(tiny_cfg(f"fork_from={tmp_path / 'nowhere'}"), tmp_path / "a")
    with pytest.raises(ValueError, match="give one of them"):
        train(tiny_cfg(f"fork_from={source_run}", "init_from=anymal_b_delta"), tmp_path / "b")
    with pytest.raises(ValueError, match="trained 2 robots, env.num_envs=4"):
        train(tiny_cfg(*LEVELS, f"fork_from={source_run}", "env.num_envs=4"), tmp_path / "c")
    from sparsevis.policy import shipped_policies

    policy_file = shipped_policies()["anymal_b_delta"] / "policy.pt"
    with pytest.raises(ValueError, match="is a policy file"):
        train(tiny_cfg(f"fork_from={policy_file}"), tmp_path / "d")
    with pytest.raises(ValueError, match="max_hours=1e-06 is already spent"):  # the source's hours count
        train(tiny_cfg(*LEVELS, f"fork_from={source_run}", "max_hours=0.000001"), tmp_path / "e")
    for name in "abcde":
        assert not (tmp_path / name).exists()
