"""The nearest-neighbour slots of the learners' observations in the mating swarm
(:mod:`mozzie_envs.mosquito.mating`): in D = 2 or 3 dimensions, each observer's k nearest
particles within reach, nearest first."""

from __future__ import annotations

import numpy as np


def _nearest_slots(own_pos: np.ndarray, own_vel: np.ndarray, pos: np.ndarray, vel: np.ndarray,
                   hidden: np.ndarray, k: int, reach: float) -> np.ndarray:
    """(B, L, k, 2D + 1): for each of L observers (own (B, L, D)), the k nearest of the
    particles ``pos``/``vel`` (B, J, D) within ``reach`` and not ``hidden`` (B, L, J):
    relative position, relative velocity, mask 1; empty slots all 0."""
    b, n_obs, d = own_pos.shape
    out = np.zeros((b, n_obs, k, 2 * d + 1))
    if k == 0 or pos.shape[1] == 0:
        return out
    rel = pos[:, None, :, :] - own_pos[:, :, None, :]  # (B, L, J, D)
    rel_v = vel[:, None, :, :] - own_vel[:, :, None, :]
    dist = np.linalg.norm(rel, axis=-1)
    dist = np.where(hidden | (dist > reach), np.inf, dist)
    order = np.argsort(dist, axis=2, kind="stable")[..., :k]
    filled = np.isfinite(np.take_along_axis(dist, order, axis=2))[..., None]
    pick = order[..., None]
    taken = order.shape[2]  # fewer than k particles: the last slots stay empty
    out[:, :, :taken] = np.concatenate([np.take_along_axis(rel, pick, axis=2),
                                        np.take_along_axis(rel_v, pick, axis=2),
                                        np.ones(filled.shape)], axis=-1) * filled
    return out
