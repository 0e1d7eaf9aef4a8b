"""The scripted intruder of §5.1.2: constant speed v_T on a straight line through O.

Part of the task, so it lives with the environment. Each intruder has an azimuth ψ (the
direction it comes from), an arrival time at O unknown to the guardians, and a path offset.
"""

from __future__ import annotations

import numpy as np


def intruder_paths(azimuth: np.ndarray, offset: float, distance: float, speed: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Start points (…, 2) at ``distance`` from O on the side ψ, and velocities (…, 2) toward O.

    The path is shifted sideways by ``offset`` (its distance from O), so it passes O at its
    closest point; the start lies ``distance`` from O along the path.
    """
    heading = np.stack([np.cos(azimuth), np.sin(azimuth)], axis=-1)  # from O toward the start
    side = np.stack([-heading[..., 1], heading[..., 0]], axis=-1)
    along = np.sqrt(max(distance**2 - offset**2, 0.0))
    start = along * heading + offset * side
    return start, -speed * heading


def appear_times(arrival: np.ndarray, offset: float, distance: float, speed: float) -> np.ndarray:
    """When an intruder must appear at its start point to pass O's closest point at ``arrival``."""
    return arrival - np.sqrt(max(distance**2 - offset**2, 0.0)) / speed
