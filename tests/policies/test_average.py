"""Averaging a run's snapshots (``policy.average_payloads``, ``scripts/average_policies.py``):
the networks' element-wise mean, configs of one run only, and a file that loads and acts."""

from __future__ import annotations

import copy
import importlib.util
from pathlib import Path

import pytest
import torch
from tensordict import TensorDict

from sparsevis.checkpoint import load_checked, save_checked
from sparsevis.policy import LoadedPolicy, average_payloads, load_policy, shipped_policies

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "average_policies.py"


@pytest.fixture(scope="module")
def shipped():
    return load_checked(shipped_policies()["anymal_b_delta"] / "policy.pt")


def shifted(payload, delta: float) -> dict:
    """The payload with every float tensor of both networks moved by ``delta``."""
    out = copy.deepcopy(payload)
    for net in ("actor", "critic"):
        out[net] = {k: v + delta if v.is_floating_point() else v for k, v in out[net].items()}
    return out


def observation(policy: LoadedPolicy, rows: int = 4) -> TensorDict:
    g = torch.Generator().manual_seed(0)
    return TensorDict(
        proprio=torch.randn(rows, 37, generator=g), rays=torch.rand(rows, 11, generator=g) * 3, batch_size=[rows]
    )


def test_the_average_is_the_element_wise_mean_and_acts_as_a_policy(shipped, tmp_path):
    averaged = average_payloads([shifted(shipped, -0.1), shifted(shipped, 0.3)], ["a.pt", "b.pt"])
    for net in ("actor", "critic"):
        for key, value in shipped[net].items():
            expected = value + 0.1 if value.is_floating_point() else value
            torch.testing.assert_close(averaged[net][key], expected, rtol=1e-6, atol=1e-6)
    assert averaged["meta"]["averaged_from"] == ["a.pt", "b.pt"]
    save_checked(averaged, tmp_path / "avg.pt")
    same = average_payloads([shipped, shipped], ["x", "y"])  # the mean of one policy is that policy
    save_checked(same, tmp_path / "same.pt")
    original = load_policy("anymal_b_delta")
    td = observation(original)
    torch.testing.assert_close(
        load_policy(tmp_path / "same.pt").act(td.clone())["action"], original.act(td.clone())["action"]
    )
    assert load_policy(tmp_path / "avg.pt").act(td.clone())["action"].shape == (4, 12)


def test_only_snapshots_of_one_run_average(shipped):
    other = copy.deepcopy(shipped)
    other["env_cfg"] = {**other["env_cfg"], "control_dt": 0.02}
    with pytest.raises(ValueError, match=r"^'b\.pt': its env_cfg differs from 'a\.pt''s"):
        average_payloads([shipped, other], ["a.pt", "b.pt"])
    wider = copy.deepcopy(shipped)
    wider["actor"] = {**wider["actor"], "extra.weight": torch.zeros(2)}
    with pytest.raises(ValueError, match=r"'b\.pt': its actor's tensors differ"):
        average_payloads([shipped, wider], ["a.pt", "b.pt"])
    with pytest.raises(ValueError, match="two or more payloads"):
        average_payloads([shipped], ["a.pt"])


def test_the_script_refuses_an_existing_out_and_a_missing_input(shipped, tmp_path, capsys):
    spec = importlib.util.spec_from_file_location("average_policies", SCRIPT)
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    a, out = tmp_path / "a.pt", tmp_path / "out.pt"
    save_checked(shipped, a)
    out.write_bytes(b"kept")
    assert script.main([str(a), str(a), "--out", str(out)]) == 2
    assert out.read_bytes() == b"kept" and "exists" in capsys.readouterr().err
    assert script.main([str(a), str(tmp_path / "none.pt"), "--out", str(tmp_path / "new.pt")]) == 2
    assert "none.pt" in capsys.readouterr().err and not (tmp_path / "new.pt").exists()
    assert script.main([str(a), str(a), "--out", str(tmp_path / "new.pt")]) == 0
    assert load_policy(tmp_path / "new.pt").meta["averaged_from"] == [str(a), str(a)]
