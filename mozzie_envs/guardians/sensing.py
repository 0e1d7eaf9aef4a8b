"""Observation building for the guardians task: the K nearest perceived agents per observer."""

from __future__ import annotations

import numpy as np

from mozzie_envs.core.kernels import nearest_slots, relative_states
from mozzie_envs.guardians import layout


def guardian_observations(batch) -> np.ndarray:
    """Egocentric guardian observations (B, N_P, 4 + 7K); see :mod:`layout`."""
    NP, NT, B = batch.n_guardians, batch.n_intruders, batch.num_envs
    alert = np.zeros((B, NP, NP + NT), bool)
    alert[:, :, :NP] = batch.received.transpose(0, 2, 1)  # the bit from sender j to receiver i
    flag = np.zeros((B, NP, NP + NT))
    flag[:, :, NP:] = np.where(batch.lock, layout.RECOGNISED_INTRUDER, layout.PERCEIVED_INTRUDER)
    out = np.empty((B, NP, batch.obs_size))
    out[..., 0:2] = batch.pos[:, :NP]
    out[..., 2:4] = batch.vel[:, :NP]
    nearest_slots(out[..., layout.OWN_SIZE:], batch.visible, batch.dist, batch.rel, alert, flag)
    return out


def intruder_observations(batch) -> np.ndarray:
    """Intruder observations (B, N_T, 6 + 7K_T); see :mod:`layout`."""
    NP, NT, B = batch.n_guardians, batch.n_intruders, batch.num_envs
    N = batch.pos.shape[1]
    cfg = batch.config
    # Intruders come after the guardians: reverse the agent axis so they are the first observers.
    rel, dist = relative_states(batch.pos[:, ::-1], batch.vel[:, ::-1], NT)
    rel, dist = rel[:, ::-1, ::-1], dist[:, ::-1, ::-1]
    active = batch.present
    exists = np.concatenate([~batch.retired, active], axis=1)  # (B, N)
    not_self = ~np.eye(NT, N, k=NP, dtype=bool)
    visible = (dist <= cfg.sense_range) & exists[:, None, :] & not_self & active[:, :, None]
    guardian = np.zeros((B, NT, N), bool)
    guardian[:, :, :NP] = True
    out = np.empty((B, NT, batch.intruder_obs_size))
    out[..., 0:2] = -batch.pos[:, NP:]
    out[..., 2:4] = batch.vel[:, NP:]
    out[..., 4] = active
    out[..., 5] = batch.intruded
    nearest_slots(out[..., layout.INTRUDER_OWN_SIZE:], visible, dist, rel, guardian, ~guardian)
    return out
