"""Observation building for the guardians task: K-nearest slots gathered in one indexing pass."""

from __future__ import annotations

import numpy as np

from mozzie_envs.guardians import layout


def nearest_slots(out: np.ndarray, visible: np.ndarray, dist: np.ndarray, rel: np.ndarray,
                  first: np.ndarray, second: np.ndarray) -> None:
    """Write the slots of the nearest visible agents for each of M observers into ``out``.

    ``out`` is a (B, M, K·7) view; ``visible``/``dist`` are (B, M, N); ``rel`` (B, M, N, 4) the
    relative positions and velocities (contiguous); ``first``/``second`` (B, M, N) the slot's two
    flags. Only the chosen entries are gathered (one flat index), nearest first; empty slots
    are zeros.
    """
    B, M, N = dist.shape
    k = out.shape[-1] // layout.SLOT_SIZE
    take = min(k, N)
    order = np.argsort(np.where(visible, dist, np.inf), axis=-1, kind="stable")[..., :take]
    flat = (order + (np.arange(B * M) * N).reshape(B, M, 1)).ravel()
    mask = visible.reshape(-1)[flat]
    slots = np.empty((B * M * take, layout.SLOT_SIZE))
    slots[:, 0:4] = rel.reshape(-1, 4)[flat] * mask[:, None]
    slots[:, 4] = first.reshape(-1)[flat] & mask
    slots[:, 5] = second.reshape(-1)[flat] & mask
    slots[:, 6] = mask
    view = out.reshape(B, M, k, layout.SLOT_SIZE)
    view[:, :, :take] = slots.reshape(B, M, take, layout.SLOT_SIZE)
    view[:, :, take:] = 0.0


def guardian_observations(batch) -> np.ndarray:
    """Egocentric guardian observations (B, N_P, 4 + 7K); see :mod:`layout`."""
    NP, NT, B = batch.n_guardians, batch.n_intruders, batch.num_envs
    alert = np.zeros((B, NP, NP + NT), bool)
    alert[:, :, :NP] = batch.received.transpose(0, 2, 1)  # the bit from sender j to receiver i
    flag = np.zeros((B, NP, NP + NT), bool)
    flag[:, :, NP:] = batch.lock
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
    state = np.concatenate([batch.pos, batch.vel], axis=-1)
    rel = state[:, None, :, :] - state[:, NP:, None, :]  # (B, N_T, N, 4)
    dist = np.sqrt(np.einsum("bijd,bijd->bij", rel[..., 0:2], rel[..., 0:2]))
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
