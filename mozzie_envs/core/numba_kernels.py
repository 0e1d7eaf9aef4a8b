"""The compiled (numba) kernels behind :mod:`mozzie_envs.core.kernels`, which documents them,
holds their NumPy references and picks between the two: each computes the same values as its
reference, bit for bit (``tests/test_kernels.py``). They are defined only where numba imports
(``MOZZIE_KERNELS=numpy`` keeps it out, and ``numba`` is then None).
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


if numba is not None:

    @numba.njit(cache=True, nogil=True, inline="always")
    def _sort_visible(visible_row, dist_row, order, sorted_dist):  # pragma: no cover
        """Insertion sort of the visible agents by distance (stable); returns their count."""
        count = 0
        for j in range(dist_row.shape[0]):
            if visible_row[j]:
                d = dist_row[j]
                p = count
                while p > 0 and sorted_dist[p - 1] > d:
                    order[p] = order[p - 1]
                    sorted_dist[p] = sorted_dist[p - 1]
                    p -= 1
                order[p] = j
                sorted_dist[p] = d
                count += 1
        return count

    @numba.njit(cache=True, nogil=True, inline="always")
    def _write_relative_state(out, b, i, base, pos, vel, j, o):  # pragma: no cover
        """Slot fields 0–3 of observer i: agent j's position and velocity relative to agent o."""
        out[b, i, base] = pos[b, j, 0] - pos[b, o, 0]
        out[b, i, base + 1] = pos[b, j, 1] - pos[b, o, 1]
        out[b, i, base + 2] = vel[b, j, 0] - vel[b, o, 0]
        out[b, i, base + 3] = vel[b, j, 1] - vel[b, o, 1]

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
                count = _sort_visible(visible[b, i], dist[b, i], order, sorted_dist)
                for s in range(k):
                    base = C + s * SLOT_SIZE
                    if s < count:
                        j = order[s]
                        _write_relative_state(out, b, i, base, pos, vel, j, o)
                        out[b, i, base + 4] = 1.0 * first[b, i, j]
                        out[b, i, base + 5] = 1.0 * second[b, i, j]
                        out[b, i, base + 6] = 1.0
                    else:
                        for c in range(SLOT_SIZE):
                            out[b, i, base + c] = 0.0

    @numba.njit(cache=True, nogil=True, inline="always")
    def _keep_nearest(order, kept_dist, kept, k, d, j):  # pragma: no cover
        """Insert agent j at distance d among the k nearest kept so far, ordered by (d, j) (as
        the stable sort of the reference orders them whatever order agents come in); returns
        the new number kept. k >= 1."""
        p = kept
        if p == k:
            last = k - 1
            if kept_dist[last] < d or (kept_dist[last] == d and order[last] < j):
                return kept
            p = last
        while p > 0 and (kept_dist[p - 1] > d or (kept_dist[p - 1] == d and order[p - 1] > j)):
            order[p] = order[p - 1]
            kept_dist[p] = kept_dist[p - 1]
            p -= 1
        order[p] = j
        kept_dist[p] = d
        return min(kept + 1, k)

    @numba.njit(cache=True, nogil=True, inline="always")
    def _bin_agents(pos, b, M, retired, present, sense_range, cell_of, cell_start, items,
                    grid):  # pragma: no cover
        """A cell list of environment b's agents that can be perceived: square cells of side
        h >= ρ_s (a perceived agent is in the observer's cell or one of its 8 neighbours),
        agents in index order within a cell (a counting sort). grid: (x0, y0, h, nx, ny).
        Returns 1 when binned, 0 where no agent can be perceived, -1 where the extent is not
        finite (the caller scans all pairs)."""
        N = pos.shape[1]
        x0 = y0 = np.inf
        x1 = y1 = -np.inf
        for j in range(N):
            if (not retired[b, j]) if j < M else present[b, j - M]:
                x0, x1 = min(x0, pos[b, j, 0]), max(x1, pos[b, j, 0])
                y0, y1 = min(y0, pos[b, j, 1]), max(y1, pos[b, j, 1])
        if x0 > x1:
            return 0
        if not np.isfinite(x1 - x0) or not np.isfinite(y1 - y0):
            return -1
        # A margin far above rounding, so that two agents ρ_s apart are never two cells apart.
        h = sense_range * (1.0 + 1e-6)
        cap = cell_start.shape[0] - 1
        nx, ny = int((x1 - x0) / h) + 1, int((y1 - y0) / h) + 1
        while nx * ny > cap:  # agents far apart: larger cells keep the grid within 4N cells
            h *= 2.0
            nx, ny = int((x1 - x0) / h) + 1, int((y1 - y0) / h) + 1
        cells = nx * ny
        cell_start[:cells + 1] = 0
        for j in range(N):
            if (not retired[b, j]) if j < M else present[b, j - M]:
                cx = min(int((pos[b, j, 0] - x0) / h), nx - 1)
                cy = min(int((pos[b, j, 1] - y0) / h), ny - 1)
                cell_of[j] = cy * nx + cx
                cell_start[cell_of[j] + 1] += 1
            else:
                cell_of[j] = -1
        for c in range(cells):
            cell_start[c + 1] += cell_start[c]
        for j in range(N):  # agents in index order within each cell
            c = cell_of[j]
            if c >= 0:
                items[cell_start[c]] = j
                cell_start[c] += 1
        for c in range(cells - 1, 0, -1):  # each cursor ran to its cell's end: shift them back
            cell_start[c] = cell_start[c - 1]
        cell_start[0] = 0
        grid[0], grid[1], grid[2], grid[3], grid[4] = x0, y0, h, nx, ny
        return 1

    @numba.njit(cache=True, nogil=True, inline="always")
    def _received(received, link_bits, link_retired, link_pos, channel_range, implicit, b, j,
                  i):  # pragma: no cover
        """The alert bit from guardian j to guardian i: ``received[b, j, i]``, or with
        ``implicit`` the plain link of :func:`alert_links_numpy` from the geometry it was sent
        in (``link_pos``), worked out here rather than kept as a (B, M, M) array."""
        if not implicit:
            return received[b, j, i]
        if not link_bits[b, j] or link_retired[b, i] or i == j:
            return False
        dx = link_pos[b, i, 0] - link_pos[b, j, 0]
        dy = link_pos[b, i, 1] - link_pos[b, j, 1]
        return np.sqrt(dx * dx + dy * dy) <= channel_range

    @numba.njit(cache=True, nogil=True)
    def _guardian_slots_kernel(out, pos, vel, retired, present, received, link_bits,
                               link_retired, link_pos, channel_range, implicit, lock,
                               sense_range, full, cells, recognised, perceived,
                               filled):  # pragma: no cover
        B, N = pos.shape[0], pos.shape[1]
        M = retired.shape[1]
        k = (out.shape[2] - 4) // SLOT_SIZE
        order = np.empty(max(k, 1), np.int64)
        kept_dist = np.empty(max(k, 1))
        row_dist = np.empty(N + 1)  # one past the kept: the last candidate is written
        row_item = np.empty(N + 1, np.int64)
        row_visible = np.empty(N, np.bool_)
        item_x, item_y = np.empty(N), np.empty(N)
        cell_of = np.empty(N, np.int64)
        cell_start = np.empty(max(64, 4 * N) + 1, np.int64)
        items = np.empty(N, np.int64)
        grid = np.empty(5)
        recognised32, perceived32 = np.float32(recognised), np.float32(perceived)
        use_cells = cells and not full
        for b in range(B):  # one environment at a time, from its particles (all in cache)
            binned = -1
            if use_cells:
                binned = _bin_agents(pos, b, M, retired, present, sense_range, cell_of,
                                     cell_start, items, grid)
            if binned == 1:  # the positions in cell order, read in sequence by the scans
                for q in range(cell_start[int(grid[3] * grid[4])]):
                    item_x[q] = pos[b, items[q], 0]
                    item_y[q] = pos[b, items[q], 1]
            for i in range(M):
                out[b, i, 0] = pos[b, i, 0]
                out[b, i, 1] = pos[b, i, 1]
                out[b, i, 2] = vel[b, i, 0]
                out[b, i, 3] = vel[b, i, 1]
                count = kept = 0
                if retired[b, i] or binned == 0:
                    pass  # a retired guardian perceives nothing; nor does anyone in an empty sky
                elif binned == 1:  # the agents of the 3 × 3 cells around guardian i
                    x0, y0, h, nx, ny = grid[0], grid[1], grid[2], int(grid[3]), int(grid[4])
                    cx = min(int((pos[b, i, 0] - x0) / h), nx - 1)
                    cy = min(int((pos[b, i, 1] - y0) / h), ny - 1)
                    px, py = pos[b, i, 0], pos[b, i, 1]
                    near = 0
                    for gy in range(max(cy - 1, 0), min(cy + 2, ny)):
                        row = gy * nx
                        # The three cells of a row are contiguous in the cell list.
                        first = cell_start[row + max(cx - 1, 0)]
                        last = cell_start[row + min(cx + 2, nx)]
                        for q in range(first, last):
                            dx = item_x[q] - px
                            dy = item_y[q] - py
                            d = np.sqrt(dx * dx + dy * dy)
                            j = items[q]
                            # Kept without a branch (most candidates are out of range: a branch
                            # on it would be mispredicted half the time).
                            row_dist[near] = d
                            row_item[near] = j
                            near += (d <= sense_range) & (j != i)
                    count = near
                    if k:
                        for q in range(near):
                            kept = _keep_nearest(order, kept_dist, kept, k, row_dist[q],
                                                 row_item[q])
                else:  # all pairs, as the reference: the distances first (a loop that vectorises)
                    for j in range(N):
                        dx = pos[b, j, 0] - pos[b, i, 0]
                        dy = pos[b, j, 1] - pos[b, i, 1]
                        d = np.sqrt(dx * dx + dy * dy)
                        row_dist[j] = d
                        exists = (not retired[b, j]) if j < M else present[b, j - M]
                        row_visible[j] = (full or d <= sense_range) and exists and j != i
                    for j in range(N):
                        if row_visible[j]:
                            count += 1
                            if k:
                                kept = _keep_nearest(order, kept_dist, kept, k, row_dist[j], j)
                # Slots from filled[b, i] on hold zeros already: leave them untouched.
                end = min(k, max(count, filled[b, i]))
                filled[b, i] = kept
                for s in range(end):
                    base = 4 + s * SLOT_SIZE
                    if s < kept:
                        j = order[s]
                        _write_relative_state(out, b, i, base, pos, vel, j, i)
                        if j < M:
                            bit = _received(received, link_bits, link_retired, link_pos,
                                            channel_range, implicit, b, j, i)
                            out[b, i, base + 4] = 1.0 * bit
                            out[b, i, base + 5] = 0.0
                        else:
                            out[b, i, base + 4] = 0.0
                            flag = recognised32 if lock[b, i, j - M] else perceived32
                            out[b, i, base + 5] = 1.0 * flag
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

    @numba.njit(cache=True, nogil=True)
    def _perceive_kernel(lock, to_intruders, pos, retired, present, sense_range,
                         recognise_range, full):  # pragma: no cover
        B, M, T = lock.shape
        for b in range(B):
            for i in range(M):
                out_i = retired[b, i]
                for t in range(T):
                    j = M + t
                    dx = pos[b, j, 0] - pos[b, i, 0]
                    dy = pos[b, j, 1] - pos[b, i, 1]
                    d = np.sqrt(dx * dx + dy * dy)
                    to_intruders[b, i, t] = d
                    if full:
                        held = True
                    else:
                        held = (lock[b, i, t] and d <= sense_range) or d < recognise_range
                    lock[b, i, t] = held and present[b, t] and not out_i

    @numba.njit(cache=True, nogil=True)
    def _alert_links_kernel(bits, retired, pos, channel_range):  # pragma: no cover
        B, M = retired.shape
        link = np.empty((B, M, M), np.bool_)
        for b in range(B):
            for i in range(M):
                for j in range(M):
                    dx = pos[b, j, 0] - pos[b, i, 0]
                    dy = pos[b, j, 1] - pos[b, i, 1]
                    link[b, i, j] = (bits[b, i] and not retired[b, j] and i != j
                                     and np.sqrt(dx * dx + dy * dy) <= channel_range)
        return link


# --------------------------------------------------------------------------- swarming forces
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


if numba is not None:

    @numba.njit(cache=True, nogil=True)
    def _commanded_accelerations_kernel(actions, limit, out):  # pragma: no cover
        for i in range(actions.shape[0]):
            x = min(max(actions[i, 0], -1.0), 1.0) * limit  # np.clip's order: max, then min
            y = min(max(actions[i, 1], -1.0), 1.0) * limit
            scale = min(1.0, limit / max(np.sqrt(x * x + y * y), 1e-300))
            out[i, 0] = x * scale
            out[i, 1] = y * scale


if numba is not None:

    @numba.njit(cache=True, nogil=True)
    def _integrate_zoh_kernel(pos, vel, acc, dt, half_dt2):  # pragma: no cover
        for b in range(pos.shape[0]):
            p, v, a = pos[b], vel[b], acc[b]
            for j in range(p.shape[0]):  # NumPy's order: p += v·dt + (½dt²)·a, then v += a·dt
                vj, aj = v[j], a[j]
                p[j] = p[j] + (vj * dt + half_dt2 * aj)
                v[j] = vj + aj * dt
