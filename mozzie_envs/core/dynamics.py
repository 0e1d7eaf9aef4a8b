"""Planar unit-mass point particles: exact integration and acceleration saturation.

All functions act on arrays shaped ``(..., 2)`` (typically ``(B, N, 2)``: B environments,
N particles) and never loop in Python.
"""

from __future__ import annotations

import numpy as np

from mozzie_envs.core import kernels

#: Saturation rules accepted by :func:`saturate`.
SATURATION_MODES = ("norm", "component")


def integrate_zoh(pos: np.ndarray, vel: np.ndarray, acc: np.ndarray, dt: float) -> None:
    """Advance double integrators by ``dt`` under a constant acceleration, in place.

    Zero-order hold is exact for the model (A1): p' = p + v dt + a dt²/2, v' = v + a dt.
    (B, N, 2) arrays of the same shape take the compiled kernel, the same operations.
    """
    if isinstance(acc, np.ndarray) and kernels.integrate_zoh_3d(pos, vel, acc, dt):
        return
    pos += vel * dt + (0.5 * dt * dt) * acc
    vel += acc * dt


def saturate_norm(acc: np.ndarray, limit: float | np.ndarray | None) -> np.ndarray:
    """Scale every vector whose norm exceeds ``limit`` down to ``limit``, keeping its direction.

    This is the experiments' motor rule (§4.3.3) and the guardians' (5.19). ``limit=None`` means
    unlimited (the theory's assumption) and returns ``acc`` unchanged.
    """
    if limit is None:
        return acc
    compiled = kernels.saturate_norm_2d(acc, limit)
    if compiled is not None:
        return compiled
    norm = np.sqrt(np.einsum("...i,...i->...", acc, acc))
    scale = np.minimum(1.0, np.asarray(limit) / np.maximum(norm, 1e-300))
    return acc * scale[..., None]


def saturate_components(acc: np.ndarray, limit: float | np.ndarray | None) -> np.ndarray:
    """Clip each component to ``[-limit, limit]`` (the per-direction bound of §4.2.5)."""
    if limit is None:
        return acc
    lim = np.asarray(limit)[..., None] if np.ndim(limit) else limit
    return np.clip(acc, -lim, lim)


def saturate(acc: np.ndarray, limit: float | np.ndarray | None, mode: str = "norm") -> np.ndarray:
    """Saturate accelerations by ``mode``: ``"norm"`` (direction kept) or ``"component"``."""
    if mode == "norm":
        return saturate_norm(acc, limit)
    if mode == "component":
        return saturate_components(acc, limit)
    raise ValueError(f"saturation mode={mode!r} must be one of {SATURATION_MODES}")
