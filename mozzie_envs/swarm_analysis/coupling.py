"""Male–female pursuit and coupling (§3.2–3.3): the pursuit metrics, the delayed spring–damper
fit of the coupling flight and the delay margin of its characteristic equation.

Vectors are (T, D) arrays over frames (D = 2 or 3); relative quantities follow the text:
r_F/M = r_F − r_M, v_F/M = v_F − v_M, and r_M/F = −r_F/M.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mozzie_envs.swarm_analysis.trajectories import central_difference, unit_vectors

__all__ = ["PursuitMetrics", "pursuit_metrics", "close_encounter_frame", "CouplingFit",
           "fit_coupling", "fitted_acceleration", "delay_margin"]


@dataclass(frozen=True)
class PursuitMetrics:
    """Per-frame metrics of §3.2: Λ_MP = v̂_M · r̂_F/M (male pursuit), Λ_FP = v̂_F · r̂_M/F
    (female pursuit) and Λ_MC = r̂_M/F · v̂_M/F (3.1) (motion camouflage near −1)."""

    male_pursuit: np.ndarray
    female_pursuit: np.ndarray
    motion_camouflage: np.ndarray


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.sum(unit_vectors(a) * unit_vectors(b), axis=-1)


def pursuit_metrics(male_pos: np.ndarray, male_vel: np.ndarray, female_pos: np.ndarray,
                    female_vel: np.ndarray) -> PursuitMetrics:
    """Λ_MP, Λ_FP and Λ_MC (3.1) at every frame (NaN where a vector is zero or NaN)."""
    r_fm = np.asarray(female_pos, float) - np.asarray(male_pos, float)
    v_mf = np.asarray(male_vel, float) - np.asarray(female_vel, float)
    return PursuitMetrics(male_pursuit=_dot(male_vel, r_fm),
                          female_pursuit=_dot(female_vel, -r_fm),
                          motion_camouflage=_dot(-r_fm, v_mf))


def close_encounter_frame(distance: np.ndarray, threshold: float) -> int | None:
    """§3.1: the first frame at which the male–female distance is below ``threshold`` (None if
    never)."""
    below = np.flatnonzero(np.nan_to_num(np.asarray(distance, float), nan=np.inf) < threshold)
    return int(below[0]) if below.size else None


@dataclass(frozen=True)
class CouplingFit:
    """(3.3) a_F/M(t) = −k r_F/M(t − τ) − b v_F/M(t − τ) fitted by least squares (all D
    components pooled): the gains, the delay τ = lag·dt with the best fit, its R² and adjusted
    R² (2 regressors), and the R² of every lag tried (``r_squared_by_lag``, lag 0 first)."""

    k: float
    b: float
    tau: float
    lag: int
    r_squared: float
    adjusted_r_squared: float
    samples: int
    r_squared_by_lag: tuple[float, ...]


def fit_coupling(relative_pos: np.ndarray, relative_vel: np.ndarray, dt: float,
                 max_lag: int = 5) -> CouplingFit:
    """Fit (3.3) to the relative motion r_F/M, v_F/M (T, D) sampled every ``dt`` seconds.

    The relative acceleration is the central difference (3.2) of the velocity (frames 1…T−2).
    For each lag L = 0 … ``max_lag`` frames, (k, b) is the least-squares fit without intercept
    of a(n) on −r(n − L), −v(n − L) over the frames where all are known; the lag with the
    largest R² (= 1 − SS_res / SS_tot, about the mean) is τ. Raises ValueError when fewer than
    3 samples remain."""
    r = np.asarray(relative_pos, float)
    v = np.asarray(relative_vel, float)
    if r.shape != v.shape or r.ndim != 2:
        raise ValueError(f"relative_pos {r.shape} and relative_vel {v.shape} must be the same "
                         "(T, D)")
    if not isinstance(max_lag, (int, np.integer)) or max_lag < 0:
        raise ValueError(f"max_lag={max_lag!r} must be an integer >= 0 (frames)")
    accel = central_difference(v[None], dt)[0]  # (3.2)
    accel[[0, -1]] = np.nan  # one-sided there, not (3.2)
    fits = []
    for lag in range(max_lag + 1):
        a = accel[lag:]
        x = np.stack([-r[: len(r) - lag], -v[: len(v) - lag]], axis=-1)  # (T − L, D, 2)
        keep = np.isfinite(a).all(-1) & np.isfinite(x).all((-1, -2))
        a_rows, x_rows = a[keep].reshape(-1), x[keep].reshape(-1, 2)
        if len(a_rows) < 3:
            fits.append(None)
            continue
        (k, b), *_ = np.linalg.lstsq(x_rows, a_rows, rcond=None)
        residual = a_rows - x_rows @ np.array([k, b])
        total = float(((a_rows - a_rows.mean()) ** 2).sum())
        r2 = 1.0 - float(residual @ residual) / total if total else float("nan")
        fits.append((float(k), float(b), r2, len(a_rows)))
    scored = [f[2] if f is not None and np.isfinite(f[2]) else -np.inf for f in fits]
    best = int(np.argmax(scored))
    if fits[best] is None:
        raise ValueError(f"fit_coupling: fewer than 3 samples at every lag 0..{max_lag}")
    k, b, r2, n = fits[best]
    adjusted = 1.0 - (1.0 - r2) * (n - 1) / (n - 3) if n > 3 else float("nan")
    return CouplingFit(k=k, b=b, tau=best * float(dt), lag=best, r_squared=r2,
                       adjusted_r_squared=adjusted, samples=n,
                       r_squared_by_lag=tuple(float("nan") if f is None else f[2] for f in fits))


def delay_margin(k: np.ndarray | float, b: np.ndarray | float) -> np.ndarray:
    """τ*(k, b): the smallest delay at which (3.4) λ² + bλe^{−λτ} + ke^{−λτ} = 0 has a root
    λ = iω on the imaginary axis (Fig. 3.9-a's contour), for k, b > 0.

    f(iω) = 0 splits into |k + ibω| = ω², i.e. ω² = (b² + √(b⁴ + 4k²)) / 2, and
    e^{−iωτ} (k + ibω) = ω² > 0, i.e. ωτ = arg(k + ibω) (mod 2π); the smallest τ > 0 is
    atan2(bω, k) / ω. Below it every root has a negative real part (the undelayed system,
    k, b > 0, is stable). Broadcasts; raises ValueError for gains that are not positive."""
    k = np.asarray(k, float)
    b = np.asarray(b, float)
    if not (np.all(k > 0) and np.all(b > 0)):
        raise ValueError("delay_margin: k and b must be > 0 (the undelayed (3.3) stable)")
    omega = np.sqrt((b**2 + np.sqrt(b**4 + 4.0 * k**2)) / 2.0)
    return np.arctan2(b * omega, k) / omega


def fitted_acceleration(fit: CouplingFit, relative_pos: np.ndarray, relative_vel: np.ndarray
                        ) -> np.ndarray:
    """(3.3)'s prediction −k r(t − τ) − b v(t − τ) (T, D), NaN for the first ``lag`` frames."""
    r = np.asarray(relative_pos, float)
    v = np.asarray(relative_vel, float)
    out = np.full_like(r, np.nan)
    out[fit.lag:] = -fit.k * r[: len(r) - fit.lag] - fit.b * v[: len(v) - fit.lag]
    return out
