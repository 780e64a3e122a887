"""The one git helper (sparsevis/provenance.py): training's checkpoints and evaluation's
manifest name their code the same way."""

from __future__ import annotations

import re
import subprocess

import sparsevis.evaluation.write as write
import sparsevis.training.loop as train
from sparsevis import provenance
from sparsevis.provenance import git_commit


def test_training_and_evaluation_share_one_helper():
    assert train.git_commit is git_commit
    assert write.git_commit is git_commit


def test_it_gives_the_full_hash_of_the_checkout():
    commit = git_commit()
    head = subprocess.run(
        ["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=provenance.__file__.rsplit("/", 1)[0]
    ).stdout.strip()
    if not head:  # an installed copy outside git: the None case below covers it
        assert commit is None
        return
    assert re.fullmatch(r"[0-9a-f]{40}", commit) and commit == head


def test_without_git_it_gives_none_not_a_placeholder(monkeypatch):
    def no_git(*args, **kwargs):
        raise FileNotFoundError("git")

    monkeypatch.setattr(provenance.subprocess, "run", no_git)
    assert git_commit() is None


def test_outside_a_checkout_it_gives_none(monkeypatch, tmp_path):
    real = subprocess.run  # git run in an empty folder: rev-parse fails with an empty stdout
    monkeypatch.setattr(provenance.subprocess, "run", lambda cmd, **kw: real(cmd, **{**kw, "cwd": tmp_path}))
    assert git_commit() is None
