"""Optional compiled kernels (numba) for the hot spots, with the plain NumPy versions beside.

``pair_distances`` computes every observer's distances to all agents; ``nearest_slots`` writes
each observation in one pass, its own entries and the K nearest visible agents (an insertion
sort per observer instead of a full ``argsort``), computing the relative states of just those
agents from the positions and velocities: no (B, M, N, 4) relative states are materialised,
and the kernels work one environment at a time, so a large batch adds no memory traffic beyond
the observations themselves. ``spacing_force`` and ``masked_sum`` are the neighbour sums of the
scripted swarming strategies, (5.16) and (5.24), and ``nearest_flagged`` their pursuit target
(5.5), over an observation's slots; ``saturate_norm_2d`` is the saturation (5.19). The NumPy
versions are the reference; both are stable (ties keep agent order) and agree bit for bit, the
same operations in the same order (``tests/test_kernels.py``). Set ``MOZZIE_KERNELS=numpy`` to
force the reference path.
"""

from __future__ import annotations

import os

import numpy as np

SLOT_SIZE = 7

try:  # numba is a dependency, but the package still works (slower) without it
    if os.environ.get("MOZZIE_KERNELS", "").lower() == "numpy":
        raise ImportError("MOZZIE_KERNELS=numpy")
    import numba
except ImportError:  # pragma: no cover - exercised by forcing MOZZIE_KERNELS=numpy
    numba = None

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


if numba is not None:

    @numba.njit(cache=True, nogil=True)
    def _nearest_slots_kernel(out, own, visible, dist, pos, vel, first, second,
                              start):  # pragma: no cover
        B, M, N = dist.shape
        C = own.shape[2]
        k = (out.shape[2] - C) // SLOT_SIZE
        order = np.empty(N, np.int64)
        sorted_dist = np.empty(N)
        for b in range(B):  # one observation at a time, in one pass: it stays in cache
            for i in range(M):
                for c in range(C):
                    out[b, i, c] = own[b, i, c]
                o = start + i
                count = 0
                for j in range(N):  # insertion sort of the visible agents by distance (stable)
                    if visible[b, i, j]:
                        d = dist[b, i, j]
                        p = count
                        while p > 0 and sorted_dist[p - 1] > d:
                            order[p] = order[p - 1]
                            sorted_dist[p] = sorted_dist[p - 1]
                            p -= 1
                        order[p] = j
                        sorted_dist[p] = d
                        count += 1
                for s in range(k):
                    base = C + s * SLOT_SIZE
                    if s < count:
                        j = order[s]
                        out[b, i, base] = pos[b, j, 0] - pos[b, o, 0]
                        out[b, i, base + 1] = pos[b, j, 1] - pos[b, o, 1]
                        out[b, i, base + 2] = vel[b, j, 0] - vel[b, o, 0]
                        out[b, i, base + 3] = vel[b, j, 1] - vel[b, o, 1]
                        out[b, i, base + 4] = 1.0 * first[b, i, j]
                        out[b, i, base + 5] = 1.0 * second[b, i, j]
                        out[b, i, base + 6] = 1.0
                    else:
                        for c in range(SLOT_SIZE):
                            out[b, i, base + c] = 0.0

    @numba.njit(cache=True, nogil=True)
    def _pair_distances_kernel(pos, start, count):  # pragma: no cover
        B, N = pos.shape[0], pos.shape[1]
        dist = np.empty((B, count, N))
        for b in range(B):
            for i in range(count):
                o = start + i
                for j in range(N):
                    dx = pos[b, j, 0] - pos[b, o, 0]
                    dy = pos[b, j, 1] - pos[b, o, 1]
                    dist[b, i, j] = np.sqrt(dx * dx + dy * dy)
        return dist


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


if numba is not None:

    @numba.njit(cache=True, nogil=True)
    def _spacing_force_kernel(rel_pos, rel_vel, mates, rho_0, x_0, k_s, b_s):  # pragma: no cover
        M, K = mates.shape
        out = np.empty((M, 2))
        for i in range(M):
            sx = sy = dx = dy = 0.0
            for k in range(K):  # adding the reference's zeros of the other slots changes nothing
                if not mates[i, k]:
                    continue
                rx, ry = -rel_pos[i, k, 0], -rel_pos[i, k, 1]
                d = np.sqrt(rx * rx + ry * ry)
                if d <= rho_0:
                    w = d - x_0
                    if d > 0:
                        sx += w * (rx / d)
                        sy += w * (ry / d)
                    dx += rel_vel[i, k, 0]
                    dy += rel_vel[i, k, 1]
            out[i, 0] = -k_s * sx + b_s * dx
            out[i, 1] = -k_s * sy + b_s * dy
        return out

    @numba.njit(cache=True, nogil=True)
    def _masked_sum_kernel(values, mask):  # pragma: no cover
        M, K = mask.shape
        out = np.zeros((M, 2))
        for i in range(M):
            for k in range(K):
                if mask[i, k]:
                    out[i, 0] += values[i, k, 0]
                    out[i, 1] += values[i, k, 1]
        return out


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


if numba is not None:

    @numba.njit(cache=True, nogil=True)
    def _nearest_flagged_kernel(rel_pos, rel_vel, flagged):  # pragma: no cover
        M, K = flagged.shape
        found = np.zeros(M, np.bool_)
        r = np.zeros((M, 2))
        v = np.zeros((M, 2))
        for i in range(M):
            best, best_d = -1, np.inf
            for k in range(K):
                if flagged[i, k]:
                    x, y = rel_pos[i, k, 0], rel_pos[i, k, 1]
                    d = np.sqrt(x * x + y * y)
                    if best < 0 or d < best_d:
                        best, best_d = k, d
            if best >= 0:
                found[i] = True
                for c in range(2):
                    r[i, c] = rel_pos[i, best, c]
                    v[i, c] = rel_vel[i, best, c]
        return found, r, v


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


if numba is not None:

    @numba.njit(cache=True, nogil=True)
    def _saturate_norm_kernel(acc, limit):  # pragma: no cover
        rows = acc.shape[0]
        out = np.empty((rows, 2))
        for i in range(rows):
            x, y = acc[i, 0], acc[i, 1]
            scale = min(1.0, limit / max(np.sqrt(x * x + y * y), 1e-300))
            out[i, 0] = x * scale
            out[i, 1] = y * scale
        return out


def saturate_norm_2d(acc: np.ndarray, limit: float) -> np.ndarray | None:
    """(5.19) for planar vectors (..., 2) and one scalar ``limit`` with the compiled kernel, the
    same operations as :func:`mozzie_envs.core.dynamics.saturate_norm`; None where the kernel
    does not apply (numba off, another shape, an array of limits), for the caller's NumPy path."""
    if (BACKEND != "numba" or acc.ndim < 2 or acc.shape[-1] != 2 or acc.size == 0
            or acc.dtype != np.float64 or np.ndim(limit) != 0):
        return None
    return _saturate_norm_kernel(_rows(acc, 1), float(limit)).reshape(acc.shape)
