"""Planar vector helpers on arrays shaped (..., 2)."""

from __future__ import annotations

import numpy as np


def norm(x: np.ndarray) -> np.ndarray:
    """Euclidean norms over the last axis."""
    return np.sqrt(np.einsum("...i,...i->...", x, x))


def unit(x: np.ndarray) -> np.ndarray:
    """Unit vectors; a zero vector stays zero (it has no direction)."""
    n = norm(x)[..., None]
    return np.divide(x, n, out=np.zeros_like(x), where=n > 0)


def perp(x: np.ndarray) -> np.ndarray:
    """ẑ × x: x rotated by +90°."""
    return np.stack([-x[..., 1], x[..., 0]], axis=-1)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Planar cross product a × b (its ẑ component)."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
