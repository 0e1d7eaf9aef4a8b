"""The pursuit phase of the dissertation's switching (5.9), shared by the scripted strategies
and the environment's "strategy" control: a guardian that has an intruder recognised (A3) runs
the damped-spring pursuit law (5.5) on the nearest recognised one in its observation."""

from __future__ import annotations

import math

import numpy as np

from mozzie_envs import analysis
from mozzie_envs.core import kernels
from mozzie_envs.core.dynamics import saturate_norm
from mozzie_envs.guardians.layout import GuardianObservation

#: Damping ratio b / (2√c) of the default pursuit gain b (over-damped, §5.2.2).
PURSUIT_DAMPING_RATIO = 2.0


def pursuit_gains(certificate_gain: float, c: float | None = None,
                  b: float | None = None) -> tuple[float, float]:
    """The gains (c, b) of (5.5): ``c=None`` takes the capture certificate's c (ū_P/ρ_s by
    default, the bound of (5.3)), ``b=None`` takes 2·PURSUIT_DAMPING_RATIO·√c (the text leaves
    both open)."""
    c = float(certificate_gain) if c is None else float(c)
    return c, (2.0 * PURSUIT_DAMPING_RATIO * math.sqrt(c) if b is None else float(b))


def nearest_recognised(view: GuardianObservation) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(locked (...), r_T/P (..., 2), v_T/P (..., 2)) of each guardian's nearest recognised
    intruder (A3; zeros where none is recognised)."""
    return kernels.nearest_flagged(view.rel_pos, view.rel_vel, view.recognised)


def pursue_locked(acc: np.ndarray, view: GuardianObservation, c: float, b: float,
                  accel_limit: float) -> np.ndarray:
    """(5.9) with λ_P = 1: overwrite ``acc`` (..., 2), in place, with the pursuit force (5.5)
    (β* of (A.3), ‖F‖ ≤ ū_P) where a guardian has an intruder recognised; returns that mask."""
    locked, r_rel, v_rel = nearest_recognised(view)
    if locked.any():
        acc[locked] = analysis.pursuit_force(r_rel[locked], v_rel[locked], c, b, accel_limit)
    return locked


def normalised(acc: np.ndarray, accel_limit: float) -> np.ndarray:
    """An acceleration (..., 2) in m/s² as the normalised action a / ū_P (norm ≤ 1)."""
    return saturate_norm(np.asarray(acc, dtype=float) / accel_limit, 1.0)
