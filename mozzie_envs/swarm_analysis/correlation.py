"""Unit-velocity cross correlation and the pair correlation with its optimal lag (§2.1).

Frames are indices; ``t`` runs over the record. A window or lag that reaches past the record, or a
frame where a velocity is NaN or zero, gives NaN. Defaults are §2.1's: T_w = 10 frames (0.4 s at
the 0.04 s frame interval), m_max = 4 frames (0.16 s).

Sign convention (§2.1, Fig. 2.1-c): a positive optimal lag m* of C_ij means that i follows j
(i's direction of motion repeats j's m* frames later).
"""

from __future__ import annotations

import numpy as np

from mozzie_envs.swarm_analysis.trajectories import Trajectories, unit_vectors

__all__ = ["T_W", "M_MAX", "unit_velocity_cross_correlation", "lagged_correlations",
           "optimal_lag", "pair_correlation", "correlation_matrix", "pair_values"]

#: §2.1: the time window, frames (even).
T_W = 10
#: §2.1: the largest lag searched, frames.
M_MAX = 4


def _check_window(t_w: int, m_max: int) -> None:
    if not isinstance(t_w, (int, np.integer)) or t_w < 0 or t_w % 2:
        raise ValueError(f"t_w={t_w!r} must be an even integer >= 0 (frames)")
    if not isinstance(m_max, (int, np.integer)) or m_max < 0:
        raise ValueError(f"m_max={m_max!r} must be an integer >= 0 (frames)")


def _shift(x: np.ndarray, m: int) -> np.ndarray:
    """y(t) = x(t + m) along axis -2 (frames) of (..., T, D), NaN past the record."""
    y = np.full_like(x, np.nan)
    n = x.shape[-2]
    if m >= 0:
        y[..., : n - m, :] = x[..., m:, :]
    else:
        y[..., -m:, :] = x[..., : n + m, :]
    return y


def _window_mean(x: np.ndarray, t_w: int) -> np.ndarray:
    """Mean of x over frames t − T_w/2 … t + T_w/2 (last axis), NaN if any is NaN or outside."""
    half = t_w // 2
    n = x.shape[-1]
    out = np.full(x.shape, np.nan)
    if n < t_w + 1:
        return out
    windows = np.lib.stride_tricks.sliding_window_view(x, t_w + 1, axis=-1)
    out[..., half:n - half] = windows.mean(axis=-1)
    return out


def unit_velocity_cross_correlation(v_i: np.ndarray, v_j: np.ndarray, m: int, t_w: int = T_W
                                    ) -> np.ndarray:
    """r̃_ij(m, t; T_w) of (2.2) for every frame t: the mean over n = −T_w/2 … T_w/2 of
    v̂_i(t + n + m) · v̂_j(t + n). ``v_i``, ``v_j``: (..., T, D) velocities (any leading axes
    broadcast); returns (..., T)."""
    _check_window(t_w, abs(m))
    products = np.sum(_shift(unit_vectors(v_i), m) * unit_vectors(v_j), axis=-1)
    return _window_mean(products, t_w)


def lagged_correlations(v_i: np.ndarray, v_j: np.ndarray, t_w: int = T_W, m_max: int = M_MAX
                        ) -> np.ndarray:
    """C̃_ij(m, t; T_w) = ½ (r̃_ij(m, t) + r̃_ji(−m, t)) of (2.3) for m = −m_max … m_max:
    array (2 m_max + 1, ..., T), row m + m_max."""
    _check_window(t_w, m_max)
    rows = [0.5 * (unit_velocity_cross_correlation(v_i, v_j, m, t_w)
                   + unit_velocity_cross_correlation(v_j, v_i, -m, t_w))
            for m in range(-m_max, m_max + 1)]
    return np.stack(rows)


def optimal_lag(lagged: np.ndarray) -> np.ndarray:
    """m* of (2.4) from :func:`lagged_correlations` (row m + m_max), as §2.1 restricts it: only
    lags where C̃ has a strict local maximum count (an interior m with C̃(m ∓ 1) < C̃(m): the
    ends ±m_max are no critical points, nor is a flat stretch), the largest such maximum wins
    (the smaller m between two equal ones), and with none m* = 0. Integer array of the
    trailing shape."""
    m_max = (lagged.shape[0] - 1) // 2
    centre = lagged[1:-1]
    peak = (centre > lagged[:-2]) & (centre > lagged[2:])
    score = np.where(peak, centre, -np.inf)
    best = np.argmax(score, axis=0) if len(centre) else np.zeros(lagged.shape[1:], int)
    has_peak = peak.any(axis=0) if len(centre) else np.zeros(lagged.shape[1:], bool)
    return np.where(has_peak, best + 1 - m_max, 0).astype(int)


def pair_correlation(v_i: np.ndarray, v_j: np.ndarray, t_w: int = T_W, m_max: int = M_MAX
                     ) -> tuple[np.ndarray, np.ndarray]:
    """(C_ij(t), m*(t)) of (2.3)–(2.4) for every frame: the pair correlation at the optimal lag
    and the lag (frames; positive: i follows j). NaN correlation (and m* = 0) where a window of
    some lag |m| ≤ m_max is incomplete: T_w/2 + m_max frames at each end of the record, and
    around a missing frame."""
    lagged = lagged_correlations(v_i, v_j, t_w, m_max)
    complete = np.isfinite(lagged).all(axis=0)  # every lag's window inside the record
    lag = np.where(complete, optimal_lag(lagged), 0)
    value = np.take_along_axis(lagged, (lag + m_max)[None], axis=0)[0]
    return np.where(complete, value, np.nan), lag


def correlation_matrix(trajectories: Trajectories, t_w: int = T_W, m_max: int = M_MAX
                       ) -> tuple[np.ndarray, np.ndarray]:
    """C_ij(t) and m*_ij(t) for every pair: arrays (N, N, T), NaN (and lag 0) on the diagonal.
    C is symmetric and m* antisymmetric (C̃_ji(m) = C̃_ij(−m); up to exact ties between two
    maxima); memory grows as N²·T."""
    v = trajectories.velocities
    value, lag = pair_correlation(v[:, None], v[None, :], t_w, m_max)
    diagonal = np.arange(trajectories.n_agents)
    value[diagonal, diagonal] = np.nan
    lag[diagonal, diagonal] = 0
    return value, lag


def pair_values(correlation: np.ndarray) -> np.ndarray:
    """Every finite C_ij(t) of a :func:`correlation_matrix`, each pair once (i < j): the
    sample of Figs. 2.3 / 2.7's densities."""
    i, j = np.triu_indices(correlation.shape[0], 1)
    values = correlation[i, j].ravel()
    return values[np.isfinite(values)]
