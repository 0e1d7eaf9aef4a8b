"""The batched core: planar point particles stepped for B environments at once.

Arrays are shaped ``(B, N, 2)`` (environments, particles, planar components). Nothing here
imports gymnasium or pettingzoo, and nothing loops over environments or particles per step.
"""

from mozzie_envs.core.dynamics import (
    SATURATION_MODES,
    integrate_zoh,
    saturate,
    saturate_components,
    saturate_norm,
)
from mozzie_envs.core.latency import LatencyBuffer, delay_steps
from mozzie_envs.core.los import (
    inertial_to_los,
    los_basis,
    los_rates,
    los_state,
    los_to_inertial,
    los_to_relative,
)
from mozzie_envs.core.noise import HOVERCRAFT, NO_NOISE, NOISE_PRESETS, GaussianNoise, resolve_noise
from mozzie_envs.core.streams import ChunkedStream

__all__ = [
    "SATURATION_MODES",
    "integrate_zoh",
    "saturate",
    "saturate_components",
    "saturate_norm",
    "LatencyBuffer",
    "delay_steps",
    "inertial_to_los",
    "los_basis",
    "los_rates",
    "los_state",
    "los_to_inertial",
    "los_to_relative",
    "HOVERCRAFT",
    "NO_NOISE",
    "NOISE_PRESETS",
    "GaussianNoise",
    "resolve_noise",
    "ChunkedStream",
]
