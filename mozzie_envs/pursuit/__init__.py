"""The single-pursuer environment of Chapter 4: configuration, batched task and faces."""

from mozzie_envs.pursuit.batch import METRICS, OBS_DIM, PURSUER, TARGET, PursuitBatch
from mozzie_envs.pursuit.config import (
    FIG_4_6_INITIAL_STATE,
    MODES,
    TARGETS,
    InitialState,
    PursuitConfig,
)

__all__ = [
    "METRICS",
    "OBS_DIM",
    "PURSUER",
    "TARGET",
    "PursuitBatch",
    "FIG_4_6_INITIAL_STATE",
    "MODES",
    "TARGETS",
    "InitialState",
    "PursuitConfig",
]
