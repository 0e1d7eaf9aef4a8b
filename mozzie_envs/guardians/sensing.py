"""Observation building for the guardians task: the K nearest perceived agents per observer."""

from __future__ import annotations

import numpy as np

from mozzie_envs.core.kernels import guardian_slots, nearest_slots, pair_distances
from mozzie_envs.guardians import layout


def guardian_observations(batch, out: np.ndarray | None = None,
                          filled: np.ndarray | None = None) -> np.ndarray:
    """Egocentric guardian observations (B, N_P, 4 + 7K + 2D) written into ``out`` (a fresh float32
    array if None) and returned; see :mod:`layout`. ``filled``: the slot counts of an ``out``
    that is rewritten every step (see :func:`~mozzie_envs.core.kernels.guardian_slots`)."""
    if out is None:
        out = np.empty((batch.num_envs, batch.n_guardians, batch.obs_size), layout.OBS_DTYPE)
    cfg = batch.config
    d = cfg.in_flight_steps
    end = layout.slots_end(cfg.k_neighbors)
    # The slot kernel reads K from the length of what it writes: give it the slots' part only.
    slots = out[..., :end] if d else out
    guardian_slots(slots, batch.pos, batch.vel, batch.retired, batch.present, batch.alert_link,
                   batch.lock, cfg.rho_s, cfg.full_observation, layout.RECOGNISED_INTRUDER,
                   layout.PERCEIVED_INTRUDER, filled)
    if d:
        batch.in_flight(out[..., end:].reshape(out.shape[:-1] + (d, layout.IN_FLIGHT_SIZE)))
    return out


def intruder_observations(batch) -> np.ndarray:
    """Intruder observations (B, N_T, 6 + 7K_T), float32; see :mod:`layout`."""
    NP, NT, B = batch.n_guardians, batch.n_intruders, batch.num_envs
    N = batch.pos.shape[1]
    cfg = batch.config
    dist = pair_distances(batch.pos, NP, NT)  # the intruders are agents N_P … N − 1
    active = batch.present
    exists = np.concatenate([~batch.retired, active], axis=1)  # (B, N)
    not_self = ~np.eye(NT, N, k=NP, dtype=bool)
    visible = (dist <= cfg.sense_range) & exists[:, None, :] & not_self & active[:, :, None]
    guardian = np.zeros((B, NT, N), bool)
    guardian[:, :, :NP] = True
    own = np.concatenate([-batch.pos[:, NP:], batch.vel[:, NP:], active[..., None],
                          batch.intruded[..., None]], axis=-1)
    out = np.empty((B, NT, batch.intruder_obs_size), layout.OBS_DTYPE)
    nearest_slots(out, own, visible, dist, batch.pos, batch.vel, guardian, ~guardian, start=NP)
    return out
