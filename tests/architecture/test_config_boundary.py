"""Configs are turned into plain data or the schema's dataclasses once, at the boundary
(``sparsevis/config.py`` and ``sparsevis/schema/``); components downstream take those and never
convert an OmegaConf node again (issue 30: ``to_container`` had been entered 44 times below the
entry points)."""

from __future__ import annotations

import re
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[2] / "sparsevis"
BOUNDARY = {PACKAGE / "config.py", *(PACKAGE / "schema").rglob("*.py")}
CONVERSION = re.compile(r"\bto_container\(")


def _conversions() -> list[str]:
    return [
        f"{path.relative_to(PACKAGE.parent)}:{n}: {line.strip()}"
        for path in sorted(PACKAGE.rglob("*.py"))
        if path not in BOUNDARY
        for n, line in enumerate(path.read_text().splitlines(), 1)
        if CONVERSION.search(line)
    ]


def test_no_component_converts_a_config_node_outside_the_boundary():
    assert _conversions() == []


def test_the_check_sees_a_conversion(tmp_path, monkeypatch):
    """The scan is not vacuous: a module with a conversion is reported."""
    rogue = tmp_path / "sparsevis" / "rogue.py"
    rogue.parent.mkdir()
    rogue.write_text("from omegaconf import OmegaConf\nx = OmegaConf.to_container(cfg)\n")
    monkeypatch.setattr(__import__(__name__, fromlist=["_"]), "PACKAGE", rogue.parent)
    assert _conversions() == ["sparsevis/rogue.py:2: x = OmegaConf.to_container(cfg)"]
