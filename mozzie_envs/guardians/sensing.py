"""Observation building for the guardians task: K-nearest slots gathered in one indexing pass."""

from __future__ import annotations

import numpy as np

from mozzie_envs.guardians import layout


def nearest_slots(pairs: np.ndarray, visible: np.ndarray, dist: np.ndarray, k: int) -> np.ndarray:
    """The ``k`` nearest visible entries of ``pairs`` (B, M, N, F) for each of the M observers.

    Returns (B, M, k·F): nearest first, invisible or missing slots all zeros.
    """
    B, M, N, F = pairs.shape
    take = min(k, N)
    order = np.argsort(np.where(visible, dist, np.inf), axis=-1, kind="stable")[..., :take]
    flat = order + (np.arange(B * M) * N).reshape(B, M, 1)
    out = np.zeros((B, M, k * F))
    out[..., :take * F] = (pairs * visible[..., None]).reshape(-1, F)[flat].reshape(B, M, -1)
    return out


def guardian_observations(batch) -> np.ndarray:
    """Egocentric guardian observations (B, N_P, 4 + 7K); see :mod:`layout`."""
    NP, B = batch.n_guardians, batch.num_envs
    N = batch.pos.shape[1]
    pairs = np.zeros((B, NP, N, layout.SLOT_SIZE))
    pairs[..., 0:4] = batch.rel[:, :NP]  # relative position and velocity
    pairs[:, :, :NP, 4] = batch.received.transpose(0, 2, 1)  # the bit from sender j to i
    pairs[:, :, NP:, 5] = batch.lock
    pairs[..., 6] = 1.0
    own = np.concatenate([batch.pos[:, :NP], batch.vel[:, :NP]], axis=-1)
    slots = nearest_slots(pairs, batch.visible, batch.dist[:, :NP], batch.config.k_neighbors)
    return np.concatenate([own, slots], axis=-1)


def intruder_observations(batch) -> np.ndarray:
    """Intruder observations (B, N_T, 6 + 7K_T); see :mod:`layout`."""
    NP, NT, B = batch.n_guardians, batch.n_intruders, batch.num_envs
    N = batch.pos.shape[1]
    cfg = batch.config
    active = batch.present
    exists = np.concatenate([~batch.retired, active], axis=1)  # (B, N)
    not_self = ~np.eye(NT, N, k=NP, dtype=bool)
    visible = ((batch.dist[:, NP:] <= cfg.sense_range) & exists[:, None, :] & not_self
               & active[:, :, None])
    pairs = np.zeros((B, NT, N, layout.SLOT_SIZE))
    pairs[..., 0:4] = batch.rel[:, NP:]
    pairs[:, :, :NP, 4] = 1.0
    pairs[:, :, NP:, 5] = 1.0
    pairs[..., 6] = 1.0
    own = np.concatenate([-batch.pos[:, NP:], batch.vel[:, NP:], active[..., None],
                          batch.intruded[..., None]], axis=-1)
    slots = nearest_slots(pairs, visible, batch.dist[:, NP:], cfg.intruder_k_neighbors)
    return np.concatenate([own, slots], axis=-1)
