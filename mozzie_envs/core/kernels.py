"""Optional compiled kernels (numba) for the hot spots, with the plain NumPy versions beside.

``relative_states`` computes every observer's relative positions, velocities and distances to
all agents in one pass; ``nearest_slots`` gathers the K nearest visible agents of every
observer, with an insertion sort per observer instead of a full ``argsort``, straight into the
observation. The NumPy versions are the reference; both are stable (ties keep agent order) and
agree to rounding (``tests/test_kernels.py``). Set ``MOZZIE_KERNELS=numpy`` to force the
reference path.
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

#: Which implementation :func:`nearest_slots` uses: "numba" or "numpy".
BACKEND = "numba" if numba is not None else "numpy"


def nearest_slots_numpy(out: np.ndarray, visible: np.ndarray, dist: np.ndarray, rel: np.ndarray,
                        first: np.ndarray, second: np.ndarray) -> None:
    """Reference: write the slots of the nearest visible agents of each observer into ``out``.

    ``out`` (B, M, 7K) view; ``visible``/``dist``/``first``/``second`` (B, M, N); ``rel``
    (B, M, N, 4) relative positions and velocities. Slot: [rel (4), first, second, mask];
    nearest first; empty slots zeros. ``first`` and ``second`` are bool or float (written as
    float values).
    """
    B, M, N = dist.shape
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
    def _nearest_slots_kernel(out, visible, dist, rel, first, second):  # pragma: no cover
        B, M, N = dist.shape
        k = out.shape[2] // SLOT_SIZE
        order = np.empty(N, np.int64)
        for b in range(B):
            for i in range(M):
                count = 0
                for j in range(N):  # insertion sort of the visible agents by distance (stable)
                    if visible[b, i, j]:
                        d = dist[b, i, j]
                        pos = count
                        while pos > 0 and dist[b, i, order[pos - 1]] > d:
                            order[pos] = order[pos - 1]
                            pos -= 1
                        order[pos] = j
                        count += 1
                for s in range(k):
                    base = s * SLOT_SIZE
                    if s < count:
                        j = order[s]
                        for c in range(4):
                            out[b, i, base + c] = rel[b, i, j, c]
                        out[b, i, base + 4] = 1.0 * first[b, i, j]
                        out[b, i, base + 5] = 1.0 * second[b, i, j]
                        out[b, i, base + 6] = 1.0
                    else:
                        for c in range(SLOT_SIZE):
                            out[b, i, base + c] = 0.0


def relative_states_numpy(pos: np.ndarray, vel: np.ndarray, observers: int
                          ) -> tuple[np.ndarray, np.ndarray]:
    """Reference: rel (B, M, N, 4) = (r_j − r_i, v_j − v_i) for the first M = ``observers``
    agents i and all agents j, and dist (B, M, N) = ‖r_j − r_i‖."""
    state = np.concatenate([pos, vel], axis=-1)
    rel = state[:, None, :, :] - state[:, :observers, None, :]
    dist = np.sqrt(rel[..., 0] * rel[..., 0] + rel[..., 1] * rel[..., 1])
    return rel, dist


if numba is not None:

    @numba.njit(cache=True, nogil=True)
    def _relative_states_kernel(pos, vel, observers):  # pragma: no cover
        B, N = pos.shape[0], pos.shape[1]
        rel = np.empty((B, observers, N, 4))
        dist = np.empty((B, observers, N))
        for b in range(B):
            for i in range(observers):
                for j in range(N):
                    dx = pos[b, j, 0] - pos[b, i, 0]
                    dy = pos[b, j, 1] - pos[b, i, 1]
                    rel[b, i, j, 0] = dx
                    rel[b, i, j, 1] = dy
                    rel[b, i, j, 2] = vel[b, j, 0] - vel[b, i, 0]
                    rel[b, i, j, 3] = vel[b, j, 1] - vel[b, i, 1]
                    dist[b, i, j] = np.sqrt(dx * dx + dy * dy)
        return rel, dist


def relative_states(pos: np.ndarray, vel: np.ndarray, observers: int
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Relative states and distances of the first ``observers`` agents to all agents (see
    :func:`relative_states_numpy`), compiled when numba is available."""
    if BACKEND == "numba":
        return _relative_states_kernel(pos, vel, observers)
    return relative_states_numpy(pos, vel, observers)


def nearest_slots(out: np.ndarray, visible: np.ndarray, dist: np.ndarray, rel: np.ndarray,
                  first: np.ndarray, second: np.ndarray) -> None:
    """Write the slots of the nearest visible agents of each observer into ``out`` (see
    :func:`nearest_slots_numpy`), with the compiled kernel when numba is available."""
    if BACKEND == "numba":
        _nearest_slots_kernel(out, visible, dist, rel, first, second)
    else:
        nearest_slots_numpy(out, visible, dist, rel, first, second)
