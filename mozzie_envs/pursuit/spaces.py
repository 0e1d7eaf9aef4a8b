"""Observation and action spaces of the pursuit agents (shared by every face)."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from mozzie_envs.pursuit.batch import ACT_DIM, OBS_DIM


def observation_space() -> spaces.Box:
    """[r, ṙ, rθ̇, v·ê_r, v·ê_θ] in (m, m/s, m/s, m/s, m/s); unbounded (noise can push r < 0)."""
    return spaces.Box(-np.inf, np.inf, shape=(OBS_DIM,), dtype=np.float32)


def action_space() -> spaces.Box:
    """Normalised LOS-frame acceleration [μ, σ] in [−1, 1]²."""
    return spaces.Box(-1.0, 1.0, shape=(ACT_DIM,), dtype=np.float32)


def state_space() -> spaces.Box:
    """Global state: positions then velocities of [pursuer, target], (m, m/s), shape (8,)."""
    return spaces.Box(-np.inf, np.inf, shape=(8,), dtype=np.float32)
