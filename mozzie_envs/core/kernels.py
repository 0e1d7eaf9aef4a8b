"""Optional compiled kernels (numba) for the hot spots, with the plain NumPy versions beside.

``nearest_slots`` gathers the K nearest visible agents of every observer. The compiled kernel
does the selection with an insertion sort per observer instead of a full ``argsort`` and
writes straight into the observation; the NumPy version is the reference. Both are stable
(ties keep agent order), so they produce identical observations (``tests/test_kernels.py``).
Set ``MOZZIE_KERNELS=numpy`` to force the reference path.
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
    nearest first; empty slots zeros.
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
    slots[:, 4] = np.take(first.reshape(-1), flat) & mask
    slots[:, 5] = np.take(second.reshape(-1), flat) & mask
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
                        out[b, i, base + 4] = 1.0 if first[b, i, j] else 0.0
                        out[b, i, base + 5] = 1.0 if second[b, i, j] else 0.0
                        out[b, i, base + 6] = 1.0
                    else:
                        for c in range(SLOT_SIZE):
                            out[b, i, base + c] = 0.0


def nearest_slots(out: np.ndarray, visible: np.ndarray, dist: np.ndarray, rel: np.ndarray,
                  first: np.ndarray, second: np.ndarray) -> None:
    """Write the slots of the nearest visible agents of each observer into ``out`` (see
    :func:`nearest_slots_numpy`), with the compiled kernel when numba is available."""
    if BACKEND == "numba":
        _nearest_slots_kernel(out, visible, dist, rel, first, second)
    else:
        nearest_slots_numpy(out, visible, dist, rel, first, second)
