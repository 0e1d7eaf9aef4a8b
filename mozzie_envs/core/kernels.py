"""Optional compiled kernels (numba) for the hot spots, with the plain NumPy versions beside.

``pair_distances`` computes every observer's distances to all agents; ``nearest_slots`` writes
each observation in one pass, its own entries and the K nearest visible agents (an insertion
sort per observer instead of a full ``argsort``), computing the relative states of just those
agents from the positions and velocities: no (B, M, N, 4) relative states are materialised.
The guardians' step has its own: ``perceive`` (their distances to the intruders and the locks,
A3), ``alert_links`` (the alert channel's links within range) and ``guardian_slots`` (their
observations: what each perceives, A2, worked out from the particles, its own entries and its
nearest slots with the alert bits and intruder flags read where they are kept), so that no
(B, N_P, N) array of distances, masks or slot inputs is built; and ``integrate_zoh_3d``, the
exact step without temporaries. All work one environment at a time and write into arrays the
caller keeps, so a large batch adds no memory traffic beyond those arrays. ``spacing_force`` and
``masked_sum`` are the neighbour sums of the scripted swarming strategies, (5.16) and (5.24),
and ``nearest_flagged`` their pursuit target (5.5), over an observation's slots;
``saturate_norm_2d`` is the saturation (5.19). The NumPy versions are the reference; both are
stable (ties keep agent order) and agree bit for bit, the same operations in the same order
(``tests/test_kernels.py``). Set ``MOZZIE_KERNELS=numpy`` to force the reference path. The
compiled versions are in :mod:`mozzie_envs.core.numba_kernels`; this module holds the NumPy
references and the functions that pick one (:data:`BACKEND`).

Swarms of hundreds: ``guardian_slots`` finds the agents within ρ_s with a cell list (cells of
side ρ_s, the 3 × 3 around each guardian), so that its cost per guardian stays flat as the swarm
grows at a given density, and works out the plain alert channel's bits for the agents in the
slots only (:class:`AlertLink`) rather than keeping (B, N_P, N_P) links; the scan of all pairs
stays as the reference it is tested equal to (``MOZZIE_NEIGHBOURS=all_pairs``).
"""

from __future__ import annotations

import os
from typing import NamedTuple

import numpy as np

from mozzie_envs.core.numba_kernels import SLOT_SIZE, numba

if numba is not None:
    from mozzie_envs.core.numba_kernels import (
        _alert_links_kernel,
        _commanded_accelerations_kernel,
        _guardian_slots_kernel,
        _integrate_zoh_kernel,
        _masked_sum_kernel,
        _nearest_flagged_kernel,
        _nearest_slots_kernel,
        _pair_distances_kernel,
        _perceive_kernel,
        _saturate_norm_kernel,
        _spacing_force_kernel,
    )

#: Which implementation the kernels use: "numba" or "numpy".
BACKEND = "numba" if numba is not None else "numpy"


def relative_states_numpy(pos: np.ndarray, vel: np.ndarray, start: int, count: int
                          ) -> np.ndarray:
    """Reference: rel (B, M, N, 4) = (r_j − r_i, v_j − v_i) for the M = ``count`` observers
    i = ``start`` … ``start + count − 1`` and all agents j."""
    state = np.concatenate([pos, vel], axis=-1)
    return state[:, None, :, :] - state[:, start:start + count, None, :]


def pair_distances_numpy(pos: np.ndarray, start: int, count: int) -> np.ndarray:
    """Reference: dist (B, M, N) = ‖r_j − r_i‖ for the M = ``count`` observers i = ``start`` …
    and all agents j (no (B, M, N, 4) relative states are kept)."""
    rel = pos[:, None, :, :] - pos[:, start:start + count, None, :]
    return np.sqrt(rel[..., 0] * rel[..., 0] + rel[..., 1] * rel[..., 1])


def guardian_visibility_numpy(dist: np.ndarray, retired: np.ndarray, present: np.ndarray,
                              sense_range: float, full: bool) -> np.ndarray:
    """Reference: visible (B, M, N), what the M = ``retired.shape[1]`` guardians (particles
    0 … M − 1; the intruders after them) perceive (A2): agent j within ``sense_range`` (any
    distance if ``full``) at ``dist`` (B, M, N) and in the game (a guardian not ``retired``, an
    intruder ``present``), j ≠ i, and guardian i itself not retired."""
    M, N = retired.shape[1], dist.shape[2]
    in_range = True if full else dist <= sense_range
    exists = np.concatenate([~retired, present], axis=1)
    not_self = ~np.eye(M, N, dtype=bool)
    return in_range & (exists[:, None, :] & not_self & ~retired[..., None])


def perceive_numpy(lock: np.ndarray, to_intruders: np.ndarray, pos: np.ndarray,
                   retired: np.ndarray, present: np.ndarray, sense_range: float,
                   recognise_range: float, full: bool) -> None:
    """Reference: the guardians' recognition (A3), written in place.

    The M = ``retired.shape[1]`` guardians are particles 0 … M − 1 of ``pos`` (B, N, 2), the
    N − M intruders the particles after them. ``to_intruders`` (B, M, N − M): ‖r_j − r_i‖ from
    guardian i to intruder j; ``lock`` (B, M, N − M), read and written: intruder j is
    recognised by guardian i (within ``recognise_range``, kept while within ``sense_range``;
    every present one if ``full``), if j is present and i not retired.
    """
    M = retired.shape[1]
    to_intruders[...] = pair_distances_numpy(pos, 0, M)[:, :, M:]
    if full:
        new = np.broadcast_to(present[:, None, :], lock.shape)
    else:
        new = (lock & (to_intruders <= sense_range)) | (to_intruders < recognise_range)
    lock[...] = new & present[:, None, :] & ~retired[..., None]


def alert_links_numpy(bits: np.ndarray, retired: np.ndarray, pos: np.ndarray,
                      channel_range: float) -> np.ndarray:
    """Reference: link (B, M, M) [sender i, receiver j] of the M guardians (particles 0 … M − 1
    of ``pos``): i sends (``bits`` (B, M)), j ≠ i is not ``retired`` and within
    ``channel_range`` of i."""
    M = retired.shape[1]
    dist = pair_distances_numpy(pos[:, :M], 0, M)
    return (bits[:, :, None] & ~retired[:, None, :] & (dist <= channel_range)
            & ~np.eye(M, dtype=bool))


def nearest_slots_numpy(out: np.ndarray, own: np.ndarray, visible: np.ndarray, dist: np.ndarray,
                        pos: np.ndarray, vel: np.ndarray, first: np.ndarray, second: np.ndarray,
                        start: int = 0) -> None:
    """Reference: write each observer's ``own`` (B, M, C) entries and the slots of its nearest
    visible agents into its observation ``out`` (B, M, C + 7K).

    ``visible``/``dist``/``first``/``second`` (B, M, N) for the observers ``start`` …
    ``start + M − 1``; ``pos``/``vel`` (B, N, 2) of all agents. Slot: [r_j − r_i, v_j − v_i,
    first, second, mask]; nearest first; empty slots zeros. ``first`` and ``second`` are bool
    or float (written as float values).
    """
    B, M, N = dist.shape
    own_size = own.shape[-1]
    out[..., :own_size] = own
    out = out[..., own_size:]
    rel = relative_states_numpy(pos, vel, start, M)
    k = out.shape[-1] // SLOT_SIZE
    take = min(k, N)
    order = np.argsort(np.where(visible, dist, np.inf), axis=-1, kind="stable")[..., :take]
    flat = (order + (np.arange(B * M) * N).reshape(B, M, 1)).ravel()
    mask = np.take(visible.reshape(-1), flat)
    weight = mask.astype(np.float64)
    slots = np.empty((B * M * take, SLOT_SIZE))
    # np.take is several times faster than fancy indexing for gathering whole rows.
    np.multiply(np.take(rel.reshape(-1, 4), flat, axis=0), weight[:, None], out=slots[:, 0:4])
    slots[:, 4] = np.take(first.reshape(-1), flat) * weight
    slots[:, 5] = np.take(second.reshape(-1), flat) * weight
    slots[:, 6] = weight
    view = out.reshape(B, M, k, SLOT_SIZE)
    view[:, :, :take] = slots.reshape(B, M, take, SLOT_SIZE)
    view[:, :, take:] = 0.0


def guardian_slots_numpy(out: np.ndarray, pos: np.ndarray, vel: np.ndarray,
                         retired: np.ndarray, present: np.ndarray, received: np.ndarray,
                         lock: np.ndarray, sense_range: float, full: bool, recognised: float,
                         perceived: float) -> None:
    """Reference: the observations ``out`` (B, M, 4 + 7K) of the M = ``retired.shape[1]``
    guardians (particles 0 … M − 1 of ``pos``/``vel`` (B, N, 2)): :func:`nearest_slots` over
    what they perceive (:func:`guardian_visibility_numpy`), own entries [r_i, v_i], slot entries
    ``first`` the bit ``received`` (B, M, M) [sender, receiver] from guardian j (none from an
    intruder) and ``second`` the intruder flag: 0 for a guardian, ``recognised`` where ``lock``
    (B, M, N − M), else ``perceived`` (float32 values)."""
    M = retired.shape[1]
    B, N = pos.shape[:2]
    dist = pair_distances_numpy(pos, 0, M)
    visible = guardian_visibility_numpy(dist, retired, present, sense_range, full)
    alert = np.zeros((B, M, N), bool)
    alert[:, :, :M] = received.transpose(0, 2, 1)  # the bit from sender j to receiver i
    flag = np.zeros((B, M, N), np.float32)  # 0, ½ and 1 are exact in float32
    flag[:, :, M:] = np.where(lock, recognised, perceived)
    own = np.concatenate([pos[:, :M], vel[:, :M]], axis=-1)
    nearest_slots_numpy(out, own, visible, dist, pos, vel, alert, flag)


def pair_distances(pos: np.ndarray, start: int, count: int) -> np.ndarray:
    """Distances of the observers ``start`` … ``start + count − 1`` to all agents (see
    :func:`pair_distances_numpy`), compiled when numba is available."""
    if BACKEND == "numba":
        return _pair_distances_kernel(pos, int(start), int(count))
    return pair_distances_numpy(pos, start, count)


def nearest_slots(out: np.ndarray, own: np.ndarray, visible: np.ndarray, dist: np.ndarray,
                  pos: np.ndarray, vel: np.ndarray, first: np.ndarray, second: np.ndarray,
                  start: int = 0) -> None:
    """Write the observations ``out``: own entries and the slots of the nearest visible agents
    (see :func:`nearest_slots_numpy`), with the compiled kernel when numba is available."""
    if BACKEND == "numba":
        _nearest_slots_kernel(out, own, visible, dist, pos, vel, first, second, int(start))
    else:
        nearest_slots_numpy(out, own, visible, dist, pos, vel, first, second, start)


def perceive(lock: np.ndarray, to_intruders: np.ndarray, pos: np.ndarray, retired: np.ndarray,
             present: np.ndarray, sense_range: float, recognise_range: float,
             full: bool) -> None:
    """The guardians' distances to the intruders and their locks, in place (see
    :func:`perceive_numpy`), with the compiled kernel when numba is available."""
    if BACKEND == "numba":
        _perceive_kernel(lock, to_intruders, pos, retired, present, float(sense_range),
                         float(recognise_range), bool(full))
    else:
        perceive_numpy(lock, to_intruders, pos, retired, present, sense_range,
                       recognise_range, full)


def alert_links(bits: np.ndarray, retired: np.ndarray, pos: np.ndarray,
                channel_range: float) -> np.ndarray:
    """The alert links (B, M, M) within range (see :func:`alert_links_numpy`), compiled when
    numba is available."""
    if BACKEND == "numba":
        return _alert_links_kernel(bits, retired, pos, float(channel_range))
    return alert_links_numpy(bits, retired, pos, channel_range)


class AlertLink(NamedTuple):
    """The plain alert channel of one step, kept as what it was sent from rather than as a
    (B, M, M) array: :func:`alert_links_numpy` of these is the bit from sender i to receiver j.
    ``bits`` (B, M) sent, ``retired`` (B, M) and ``pos`` (B, ≥ M, 2) when sent (guardians
    first), ``channel_range``."""

    bits: np.ndarray
    retired: np.ndarray
    pos: np.ndarray
    channel_range: float

    def dense(self) -> np.ndarray:
        """The links (B, M, M) [sender, receiver] (see :func:`alert_links`)."""
        return alert_links(self.bits, self.retired, self.pos, self.channel_range)


#: Neighbour searches of :func:`guardian_slots`.
NEIGHBOUR_SEARCHES = ("auto", "cells", "all_pairs")
#: From this many agents on, "auto" finds the perceived agents with a cell list (below it the
#: scan of all pairs is as fast; measured by ``mozzie-throughput --np-curve``).
CELL_LIST_MIN_AGENTS = 24
#: The neighbour search :func:`guardian_slots` uses when not told; ``MOZZIE_NEIGHBOURS`` sets it
#: (e.g. ``all_pairs`` to run the reference search everywhere).
NEIGHBOURS = os.environ.get("MOZZIE_NEIGHBOURS", "auto")


def guardian_slots(out: np.ndarray, pos: np.ndarray, vel: np.ndarray, retired: np.ndarray,
                   present: np.ndarray, received: np.ndarray | AlertLink, lock: np.ndarray,
                   sense_range: float, full: bool, recognised: float, perceived: float,
                   filled: np.ndarray | None = None, neighbours: str | None = None) -> None:
    """Write the guardians' observations ``out`` (see :func:`guardian_slots_numpy`), with the
    compiled kernel when numba is available; the kernel works out the distances and what is
    perceived from the particles, one environment at a time, rather than reading (B, M, N)
    arrays of them.

    ``received``: the alert bits (B, M, M) [sender, receiver], or an :class:`AlertLink`, whose
    bits the kernel works out for the agents in the slots only (no (B, M, M) array).

    ``neighbours``: how the kernel finds the agents within ρ_s: "all_pairs" scans every agent
    for every guardian (the cost per guardian grows with the swarm), "cells" bins the agents
    into a cell list of side ρ_s and scans the 3 × 3 cells around each guardian (linear in the
    swarm at a given density), "auto" the cells from :data:`CELL_LIST_MIN_AGENTS` agents on;
    None: :data:`NEIGHBOURS`.
    The observations are the same, bit for bit (``tests/test_kernels.py``); with ``full`` every
    agent is perceived and all pairs are scanned.

    ``filled`` (B, M) integers, for an ``out`` that is rewritten every step: how many slots of
    each observation may be non-zero (its filled slots when last written; every slot from it
    on must be zero), updated here. The kernel then leaves those zeros alone, so that the
    memory it touches follows the perceived agents rather than K (at B = 8,192 the
    observations are 24 MB, most of it empty slots). None: ``out`` is written whole.
    """
    neighbours = NEIGHBOURS if neighbours is None else neighbours
    if neighbours not in NEIGHBOUR_SEARCHES:
        raise ValueError(f"neighbours={neighbours!r} (or MOZZIE_NEIGHBOURS) must be one of "
                         f"{NEIGHBOUR_SEARCHES}")
    k = (out.shape[-1] - 4) // SLOT_SIZE
    if BACKEND != "numba":
        dense = received.dense() if isinstance(received, AlertLink) else received
        guardian_slots_numpy(out, pos, vel, retired, present, dense, lock, sense_range,
                             full, recognised, perceived)
        if filled is not None:
            filled[...] = k  # conservative: any slot may be non-zero
        return
    if filled is None:
        filled = np.full(retired.shape, k, np.int64)
    cells = (neighbours == "cells" or neighbours == "auto"
             and pos.shape[1] >= CELL_LIST_MIN_AGENTS)
    if isinstance(received, AlertLink):
        link, dense = received, _NO_LINKS
    else:
        link, dense = _NO_LINK, received
    _guardian_slots_kernel(out, pos, vel, retired, present, dense, link.bits, link.retired,
                           link.pos, float(link.channel_range), link is not _NO_LINK, lock,
                           float(sense_range), bool(full), bool(cells), float(recognised),
                           float(perceived), filled)


#: Placeholders for the kernel's unused alert arguments.
_NO_LINKS = np.zeros((1, 1, 1), bool)
_NO_LINK = AlertLink(np.zeros((1, 1), bool), np.zeros((1, 1), bool), np.zeros((1, 1, 2)), 0.0)


# --------------------------------------------------------------------------- swarming forces
def _compiled(slots_mask: np.ndarray) -> bool:
    """Whether the slot kernels run on this (..., K) mask: numba on, rows and slots to go over."""
    return BACKEND == "numba" and slots_mask.ndim >= 2 and slots_mask.size > 0


def _rows(a: np.ndarray, trailing: int) -> np.ndarray:
    """``a`` with its leading axes merged into one (a view where NumPy can make one)."""
    return a.reshape((-1,) + a.shape[a.ndim - trailing:])


def spacing_force_numpy(rel_pos: np.ndarray, rel_vel: np.ndarray, mates: np.ndarray,
                        rho_0: float, x_0: float, k_s: float, b_s: float) -> np.ndarray:
    """Reference: the spacing force (5.16) (..., 2) over K slots, b_s inside the sum.

    F_spac = −k_s Σ_j (‖r_i/j‖ − x_0) r̂_i/j + b_s Σ_j v_j/i over the slots j with ``mates``
    (..., K) and ‖r_i/j‖ ≤ ρ_0, where r_i/j = −``rel_pos`` (..., K, 2) and v_j/i = ``rel_vel``;
    (1 − x_0/d) r_i/j is written (d − x_0) r̂_i/j (a zero r_i/j has no direction).
    """
    r_ij = -rel_pos
    dist = np.sqrt(r_ij[..., 0] * r_ij[..., 0] + r_ij[..., 1] * r_ij[..., 1])
    near = mates & (dist <= rho_0)
    weight = np.where(near, dist - x_0, 0.0)[..., None]
    unit = np.divide(r_ij, dist[..., None], out=np.zeros_like(r_ij), where=dist[..., None] > 0)
    spring = -k_s * np.sum(weight * unit, axis=-2)
    return spring + b_s * masked_sum_numpy(rel_vel, near)


def masked_sum_numpy(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Reference: Σ_k values[..., k, :] over the slots k with ``mask`` (..., K), slot order."""
    return np.sum(np.where(mask[..., None], values, 0.0), axis=-2)


def spacing_force(rel_pos: np.ndarray, rel_vel: np.ndarray, mates: np.ndarray, rho_0: float,
                  x_0: float, k_s: float, b_s: float) -> np.ndarray:
    """The spacing force (5.16) (..., 2) (see :func:`spacing_force_numpy`), compiled when numba
    is available."""
    if not _compiled(mates):
        return spacing_force_numpy(rel_pos, rel_vel, mates, rho_0, x_0, k_s, b_s)
    out = _spacing_force_kernel(_rows(rel_pos, 2), _rows(rel_vel, 2), _rows(mates, 1),
                                float(rho_0), float(x_0), float(k_s), float(b_s))
    return out.reshape(mates.shape[:-1] + (2,))


def masked_sum(values: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """Σ over the slots with ``mask`` (see :func:`masked_sum_numpy`), compiled when numba is
    available."""
    if not _compiled(mask):
        return masked_sum_numpy(values, mask)
    return _masked_sum_kernel(_rows(values, 2), _rows(mask, 1)).reshape(mask.shape[:-1] + (2,))


def nearest_flagged_numpy(rel_pos: np.ndarray, rel_vel: np.ndarray, flagged: np.ndarray
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Reference: (any (...), rel_pos (..., 2), rel_vel (..., 2)) of the nearest slot with
    ``flagged`` (..., K) (the first of equals; zeros where none is flagged)."""
    found = flagged.any(axis=-1)
    if rel_pos.shape[-2] == 0:
        zeros = np.zeros(found.shape + (2,))
        return found, zeros, zeros.copy()
    dist = np.sqrt(rel_pos[..., 0] * rel_pos[..., 0] + rel_pos[..., 1] * rel_pos[..., 1])
    idx = np.argmin(np.where(flagged, dist, np.inf), axis=-1)[..., None, None]
    r = np.take_along_axis(rel_pos, idx, axis=-2)[..., 0, :]
    v = np.take_along_axis(rel_vel, idx, axis=-2)[..., 0, :]
    return found, np.where(found[..., None], r, 0.0), np.where(found[..., None], v, 0.0)


def nearest_flagged(rel_pos: np.ndarray, rel_vel: np.ndarray, flagged: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The nearest flagged slot of each observer (see :func:`nearest_flagged_numpy`), compiled
    when numba is available."""
    if not _compiled(flagged):
        return nearest_flagged_numpy(rel_pos, rel_vel, flagged)
    lead = flagged.shape[:-1]
    found, r, v = _nearest_flagged_kernel(_rows(rel_pos, 2), _rows(rel_vel, 2),
                                          _rows(flagged, 1))
    return found.reshape(lead), r.reshape(lead + (2,)), v.reshape(lead + (2,))


def saturate_norm_2d(acc: np.ndarray, limit: float) -> np.ndarray | None:
    """(5.19) for planar vectors (..., 2) and one scalar ``limit`` with the compiled kernel, the
    same operations as :func:`mozzie_envs.core.dynamics.saturate_norm`; None where the kernel
    does not apply (numba off, another shape, an array of limits), for the caller's NumPy path."""
    if (BACKEND != "numba" or acc.ndim < 2 or acc.shape[-1] != 2 or acc.size == 0
            or acc.dtype != np.float64 or np.ndim(limit) != 0):
        return None
    return _saturate_norm_kernel(_rows(acc, 1), float(limit)).reshape(acc.shape)


def commanded_accelerations(actions: np.ndarray, limit: float) -> np.ndarray | None:
    """The accelerations (..., 2) that normalised actions (..., A ≥ 2) command: the first two
    entries clipped to [−1, 1], scaled by ``limit`` and saturated to ‖a‖ ≤ ``limit`` (5.19), in
    one compiled pass with the operations of ``np.clip``, ``*`` and :func:`saturate_norm_2d`
    (the same values); None where the kernel does not apply (numba off, not float64, a layout
    other than C-contiguous), for the caller's NumPy path."""
    if (BACKEND != "numba" or actions.ndim < 2 or actions.shape[-1] < 2 or actions.size == 0
            or actions.dtype != np.float64 or not actions.flags.c_contiguous
            or np.ndim(limit) != 0):
        return None
    out = np.empty(actions.shape[:-1] + (2,))
    _commanded_accelerations_kernel(_rows(actions, 1), float(limit), _rows(out, 1))
    return out


def _as_rows(arrays: tuple[np.ndarray, ...]) -> tuple[np.ndarray, ...] | None:
    """Views (R, L) of equally shaped (B, M, D) arrays, written through: one row each if all are
    C-contiguous, else one per environment where every array's (M, D) block is contiguous;
    None where neither holds."""
    if all(a.flags.c_contiguous for a in arrays):
        return tuple(a.reshape(1, -1) for a in arrays)
    if all(a.strides[2] == a.itemsize and a.strides[1] == a.shape[2] * a.itemsize
           for a in arrays):
        return tuple(a.reshape(a.shape[0], -1) for a in arrays)
    return None


def integrate_zoh_3d(pos: np.ndarray, vel: np.ndarray, acc: np.ndarray, dt: float) -> bool:
    """The exact step of :func:`mozzie_envs.core.dynamics.integrate_zoh` in place with the
    compiled kernel, the same operations (no temporaries); False where the kernel does not apply
    (numba off, shapes other than three equal axes, broadcasting, another dtype, a layout it
    cannot write through), for the caller's NumPy path."""
    if (BACKEND != "numba" or pos.ndim != 3 or pos.shape != vel.shape
            or np.shape(acc) != pos.shape or pos.size == 0
            or not all(a.dtype == np.float64 for a in (pos, vel, acc))):
        return False
    rows = _as_rows((pos, vel, acc))
    if rows is None:
        return False
    dt = float(dt)
    _integrate_zoh_kernel(*rows, dt, 0.5 * dt * dt)
    return True
