"""The guardian-swarm environment of Chapter 5: configuration, batched task and faces."""

from mozzie_envs.guardians.batch import METRICS, GuardiansBatch
from mozzie_envs.guardians.config import CAPTURE_CRITERIA, GuardianInit, GuardiansConfig

__all__ = ["METRICS", "GuardiansBatch", "CAPTURE_CRITERIA", "GuardianInit", "GuardiansConfig"]
