"""Tests of the optional extras (``pip install -e ".[export,gym,sweeps,distributed,loggers]"``).

``need(module)`` imports an extra's module, or skips the test where the extra is not
installed -- except in CI (``SPARSEVIS_REQUIRE_EXTRAS=1``, set by ``.ci/run``), where a
missing extra fails the test instead of hiding it.
"""

from __future__ import annotations

import importlib
import os

import pytest


def need(module: str):
    if os.environ.get("SPARSEVIS_REQUIRE_EXTRAS") == "1":
        return importlib.import_module(module)
    return pytest.importorskip(module)
