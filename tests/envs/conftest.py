"""Fixtures of the simulation acceptance tests (helpers: envs_sim_helpers.py)."""

import pytest

from sparsevis.envs.factory import default_env_config


@pytest.fixture(scope="session")
def env_cfg() -> dict:
    """The paper's env config (conf/make_env.yaml) as a plain dict; copy before editing."""
    return default_env_config()
