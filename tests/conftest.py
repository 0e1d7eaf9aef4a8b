"""Shared fixtures."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def ray_session():
    """One local Ray instance for the whole session (Ray is slow to start); skipped without Ray."""
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install ray[rllib])")
    pytest.importorskip("ray.rllib", reason="RLlib is not installed (pip install ray[rllib])")
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False,
             configure_logging=False)
    yield ray
    ray.shutdown()
