"""Line-of-sight (LOS) geometry of Chapter 4.

The LOS frame B = (P, ê_r, ê_θ, ẑ) has ê_r pointing from the pursuer P to the target T and
ê_θ = ẑ × ê_r. The state is x = [x1, x2, x3] = [r, ṙ, rθ̇] (4.1)–(4.2); accelerations in B are
[μ, σ] (radial, normal).
"""

from __future__ import annotations

import numpy as np

from mozzie_envs.core.vectors import perp


def los_basis(rel_pos: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return (r, ê_r, ê_θ) for relative positions ``rel_pos = r_T − r_P`` shaped (..., 2)."""
    r = np.sqrt(np.einsum("...i,...i->...", rel_pos, rel_pos))
    e_r = rel_pos / np.maximum(r, 1e-12)[..., None]
    e_theta = perp(e_r)
    return r, e_r, e_theta


def inertial_to_los(vec: np.ndarray, e_r: np.ndarray) -> np.ndarray:
    """Components [along ê_r, along ê_θ] of inertial vectors ``vec`` (..., 2)."""
    radial = vec[..., 0] * e_r[..., 0] + vec[..., 1] * e_r[..., 1]
    normal = -vec[..., 0] * e_r[..., 1] + vec[..., 1] * e_r[..., 0]
    return np.stack([radial, normal], axis=-1)


def los_to_inertial(vec_los: np.ndarray, e_r: np.ndarray) -> np.ndarray:
    """Inertial vectors from LOS components [μ, σ]: μ ê_r + σ ê_θ (Fig. 4.2-b)."""
    mu, sigma = vec_los[..., 0], vec_los[..., 1]
    x = mu * e_r[..., 0] - sigma * e_r[..., 1]
    y = mu * e_r[..., 1] + sigma * e_r[..., 0]
    return np.stack([x, y], axis=-1)


def los_state(
    pos_p: np.ndarray, vel_p: np.ndarray, pos_t: np.ndarray, vel_t: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """LOS state x = [r, ṙ, rθ̇] of (4.2) and the basis ê_r, from inertial states.

    ṙ = v·ê_r and rθ̇ = v·ê_θ with v = v_T − v_P the relative velocity.
    """
    r, e_r, _ = los_basis(pos_t - pos_p)
    v_los = inertial_to_los(vel_t - vel_p, e_r)
    return np.concatenate([r[..., None], v_los], axis=-1), e_r


def los_to_relative(x: np.ndarray, theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverse of :func:`los_state`: relative position and velocity from x and the LOS angle θ."""
    e_r = np.stack([np.cos(theta), np.sin(theta)], axis=-1)
    rel_pos = x[..., 0:1] * e_r
    rel_vel = los_to_inertial(x[..., 1:3], e_r)
    return rel_pos, rel_vel


def los_rates(x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Right-hand side ẋ = f(x) + g(x)u of (4.2), with u = u_T − u_P in the LOS frame."""
    x1, x2, x3 = x[..., 0], x[..., 1], x[..., 2]
    return np.stack([x2, x3**2 / x1 + u[..., 0], -x2 * x3 / x1 + u[..., 1]], axis=-1)
