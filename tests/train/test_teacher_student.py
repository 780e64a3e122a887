"""Teacher-student training (not the paper's; issue 27's next lever): a teacher whose actor
also reads the privileged terrain features (+teacher=privileged), started from a plain policy
at exactly that policy, and an 11-ray student that learns the teacher's mean actions on the
states it visits (+student=distill, DAgger)."""

from __future__ import annotations

from dataclasses import replace

import pytest
import torch

from _train_util import (
    PLAIN_POLICY,
    load_ckpt,
    obs_dims,
    random_obs,
    randomise_weights,
    read_log,
    tiny_cfg,
    tiny_settings,
)
from sparsevis.envs.privileged import PRIVILEGED_DIM
from sparsevis.export import deployed_module
from sparsevis.policy import build_actor_critic, critic_extra_norm, load_policy, widened_state, network_config
from sparsevis.schema import ConfigError, check_rules
from sparsevis.schema.policy import NetworkPolicyConfig
from sparsevis.training.distill import distill_update, mean_action
from sparsevis.training.loop import train

PLAIN = PLAIN_POLICY
TEACHER = {**PLAIN, "actor_extra_keys": ["privileged"], "critic_obs_keys": ["proprio", "rays", "privileged"]}
DIMS = obs_dims()


def _obs(n=64, seed=0):
    return random_obs(n, seed)


def test_a_teacher_reads_the_privileged_features_with_the_critics_normaliser():
    actor, critic, _ = build_actor_critic(network_config(TEACHER), DIMS, 12)
    assert [k for k in actor.in_keys if k not in ("loc", "scale")] == ["proprio", "rays", "privileged"]
    net_norms = {id(m.extra_norm) for m in actor.modules() if hasattr(m, "extra_norm")}
    assert net_norms == {id(critic_extra_norm(critic))}  # one normaliser, updated once per batch
    td = _obs()
    other = td.clone().set("privileged", td["privileged"] + 1.0)
    randomise_weights(actor)
    with torch.no_grad():
        assert not torch.equal(mean_action(actor, td), mean_action(actor, other))


def test_a_teacher_widened_from_a_plain_policy_acts_as_it_did():
    torch.manual_seed(1)
    plain, _, norm = build_actor_critic(network_config(PLAIN), DIMS, 12)
    norm.update(torch.randn(100, 48) * 3 + 1)
    randomise_weights(plain, std=0.3)
    teacher, _, _ = build_actor_critic(network_config(TEACHER), DIMS, 12)
    teacher.load_state_dict(widened_state(plain.state_dict(), teacher))
    td = _obs(seed=2)
    with torch.no_grad():  # equal up to float32 rounding (a wider matrix product sums in another order)
        torch.testing.assert_close(mean_action(teacher, td), mean_action(plain, td), rtol=0, atol=1e-5)


def test_a_teacher_needs_the_critic_to_read_its_extra_inputs_and_only_privileged_ones():
    with pytest.raises(ConfigError, match=r"actor_extra_keys=\['privileged'\] are the critic's own inputs too"):
        check_rules(
            NetworkPolicyConfig,
            {**PLAIN, "name": "t", "critic_obs_keys": None, "actor_extra_keys": ["privileged"]},
            "policy",
        )
    with pytest.raises(ConfigError, match=r"actor_extra_keys=\['rays'\] may name only privileged"):
        check_rules(NetworkPolicyConfig, {**TEACHER, "name": "t", "actor_extra_keys": ["rays"]}, "policy")


def test_distillation_brings_the_student_to_the_teachers_actions():
    torch.manual_seed(3)
    student, _, _ = build_actor_critic(network_config(PLAIN), DIMS, 12)
    teacher_actor, _, _ = build_actor_critic(network_config(TEACHER), DIMS, 12)
    randomise_weights(teacher_actor, std=0.1)

    class Teacher:
        actor = teacher_actor

    before = {k: v.clone() for k, v in teacher_actor.state_dict().items()}
    batch = _obs(n=512, seed=4)
    optim = torch.optim.Adam(student.parameters(), lr=1e-3)
    algo = replace(tiny_settings().algo, epochs=1, minibatches=4, max_grad_norm=1.0)

    def error():
        with torch.no_grad():
            return float((mean_action(student, batch) - mean_action(teacher_actor, batch)).pow(2).sum(-1).mean())

    start = error()
    losses = [distill_update(batch, student, Teacher, optim, algo, 0.2)["loss_objective"] for _ in range(60)]
    end = error()
    assert end < 0.1 * start and losses[-1] < losses[0]
    assert all(torch.equal(before[k], v) for k, v in teacher_actor.state_dict().items())  # frozen


@pytest.fixture(scope="module")
def teacher_run(tmp_path_factory):
    run_dir = tmp_path_factory.mktemp("teacher") / "run"
    train(tiny_cfg("+teacher=privileged", "total_frames=32", "init_from=anymal_b_delta"), run_dir)
    return run_dir


def test_a_teacher_trains_from_a_shipped_policy_and_cannot_be_exported(teacher_run, tmp_path):
    teacher = load_policy(teacher_run / "checkpoints" / "last.pt")
    assert teacher.obs_keys == ["proprio", "rays", "privileged"]
    with pytest.raises(ValueError, match="obs_keys"):
        deployed_module(teacher)  # what export builds first: a teacher needs the simulator's terrain


def test_a_student_distils_the_teacher_and_the_log_holds_the_distillation_loss(teacher_run, tmp_path):
    teacher_path = teacher_run / "checkpoints" / "last.pt"
    run_dir = tmp_path / "student"
    overrides = ("+student=distill", f"distill_from={teacher_path}", "init_from=anymal_b_delta", "total_frames=32")
    train(tiny_cfg(*overrides), run_dir)
    student = load_policy(run_dir / "checkpoints" / "last.pt")
    assert student.obs_keys == ["proprio", "rays"]  # runs on the paper's sensors
    rows = read_log(run_dir)[1]
    assert len(rows) == 2 and all(float(r["policy_loss"]) > 0 for r in rows)
    assert load_ckpt(run_dir / "checkpoints" / "last.pt")["config"]["distill_from"] == str(teacher_path)


def test_a_student_without_the_privileged_features_is_refused_naming_them(teacher_run, tmp_path, no_env):
    teacher_path = teacher_run / "checkpoints" / "last.pt"
    cfg = tiny_cfg("+student=distill", f"distill_from={teacher_path}", "env.privileged_obs=false")
    with pytest.raises(ValueError, match=r"the teacher reads \['privileged'\], not among the env's observations"):
        train(cfg, tmp_path / "student")


def test_a_teacher_forked_from_a_plain_run_keeps_its_counters_and_starts_at_its_policy(smoke_run, tmp_path):
    """fork_from= with +teacher=privileged: the run's training state (counters, curriculum,
    rate), its networks widened with zero weights on the privileged inputs."""
    parent, counters, _ = smoke_run
    run_dir = tmp_path / "teacher"
    train(tiny_cfg("+teacher=privileged", f"fork_from={parent}", f"total_frames={counters['frames'] + 16}"), run_dir)
    ckpt = load_ckpt(run_dir / "checkpoints" / "last.pt")
    assert ckpt["counters"]["iteration"] == counters["iteration"] + 1
    first = next(k for k in ckpt["policy"]["actor"] if k.endswith("net.0.weight"))
    parent_first = load_ckpt(parent / "checkpoints" / "last.pt")["policy"]["actor"][first]
    assert ckpt["policy"]["actor"][first].shape[1] == parent_first.shape[1] + PRIVILEGED_DIM
