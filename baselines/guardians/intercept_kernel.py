"""The compiled form of :func:`mozzie_baselines.guardians.intercept.solve` (numba).

The same method, problem by problem in scalar loops: the NumPy form is bound by the overhead of
its many small array operations when a policy plans for a few guardians at a time. The tests
check the two against each other (``tests/test_guardian_planner.py``); with
``MOZZIE_KERNELS=numpy`` (or without numba) the NumPy form runs.
"""

from __future__ import annotations

import numpy as np

from mozzie_envs.core import kernels

numba = kernels.numba
#: Whether :func:`solve_compiled` is available.
AVAILABLE = numba is not None

if AVAILABLE:

    @numba.njit(cache=True, nogil=True)
    def _dual(lam, Rx, Ry, vx, vy, K, dt, c, u_max, eps, out_grad, out_h, out_u,
              hessian):  # pragma: no cover - compiled
        """g_ε(λ) of one problem; its gradient, −∇²g_ε and the commands into the out arrays."""
        lrx, lry, lvx, lvy = lam[0], lam[1], lam[2], lam[3]
        g = (lrx * Rx + lry * Ry + lvx * vx + lvy * vy
             - 0.25 * (lrx * lrx + lry * lry) - 0.25 * c * (lvx * lvx + lvy * lvy))
        sux = suy = saux = sauy = 0.0
        if hessian:
            out_h[:, :] = 0.0
        for j in range(K):
            a = dt * dt * (K - j - 0.5)
            wx = a * lrx + dt * lvx
            wy = a * lry + dt * lvy
            n = np.sqrt(wx * wx + wy * wy)
            if n <= 2.0 * eps * u_max:
                scale = 1.0 / (2.0 * eps)
                g -= n * n / (4.0 * eps)
                beta = 0.0
            else:
                scale = u_max / n
                g += eps * u_max * u_max - u_max * n
                beta = -scale
            ux, uy = wx * scale, wy * scale
            out_u[j, 0], out_u[j, 1] = ux, uy
            sux += ux
            suy += uy
            saux += a * ux
            sauy += a * uy
            if hessian:
                ex, ey = (wx / n, wy / n) if n > 1e-12 else (0.0, 0.0)
                mxx = scale + beta * ex * ex
                mxy = beta * ex * ey
                myy = scale + beta * ey * ey
                # A_jᵀ M A_j with A_j = [a I, dt I]: blocks a²M, a dt M, dt²M.
                for p, q, wgt in ((0, 0, a * a), (0, 2, a * dt), (2, 2, dt * dt)):
                    out_h[p, q] += wgt * mxx
                    out_h[p, q + 1] += wgt * mxy
                    out_h[p + 1, q] += wgt * mxy
                    out_h[p + 1, q + 1] += wgt * myy
        out_grad[0] = Rx - 0.5 * lrx - saux
        out_grad[1] = Ry - 0.5 * lry - sauy
        out_grad[2] = vx - 0.5 * c * lvx - dt * sux
        out_grad[3] = vy - 0.5 * c * lvy - dt * suy
        if hessian:
            for p in range(2):
                for q in range(2):
                    out_h[2 + p, q] = out_h[q, 2 + p]
            out_h[0, 0] += 0.5
            out_h[1, 1] += 0.5
            out_h[2, 2] += 0.5 * c
            out_h[3, 3] += 0.5 * c
        return g

    @numba.njit(cache=True, nogil=True)
    def _solve_kernel(r, v, horizon, dt, c, u_max, level, has_level, tol, steps, schedule,
                      width):  # pragma: no cover - compiled
        P = r.shape[0]
        upper = np.empty(P)
        lower = np.empty(P)
        commands = np.zeros((P, width, 2))
        lams = np.empty((P, 4))
        grad = np.empty(4)
        neg_h = np.empty((4, 4))
        u = np.empty((max(width, 1), 2))
        trial = np.empty(4)
        best = np.empty(4)
        tmp_g = np.empty(4)
        tmp_h = np.empty((4, 4))
        fractions = (1.0, 0.5, 0.25, 0.1, 0.01, 1e-4, 1e-8)
        for p in range(P):
            K = horizon[p]
            t = K * dt
            Rx, Ry = r[p, 0] + t * v[p, 0], r[p, 1] + t * v[p, 1]
            vx, vy = v[p, 0], v[p, 1]
            lam = np.array([2.0 * Rx, 2.0 * Ry, 2.0 * vx / c, 2.0 * vy / c])
            up = Rx * Rx + Ry * Ry + (vx * vx + vy * vy) / c
            lo = -np.inf
            for eps in schedule:
                g = _dual(lam, Rx, Ry, vx, vy, K, dt, c, u_max, eps, grad, neg_h, u, True)
                for _ in range(steps):
                    step = np.linalg.solve(neg_h, grad)
                    if grad @ step <= 1e-13 * max(1.0, abs(g)):
                        break
                    # The best of the Newton step's fractions; only if none gains, the point
                    # shrunk toward 0 (the conical case, see intercept._newton).
                    best_g = g
                    for k in range(len(fractions)):
                        if k == 3 and best_g > g:
                            break
                        f = fractions[k]
                        for i in range(4):
                            trial[i] = lam[i] + f * step[i] if k < 3 else lam[i] * f
                        gt = _dual(trial, Rx, Ry, vx, vy, K, dt, c, u_max, eps, tmp_g, tmp_h,
                                   u, False)
                        if gt > best_g:
                            best_g = gt
                            best[:] = trial
                    if not best_g > g + 1e-15 * max(1.0, abs(g)):
                        break
                    lam[:] = best
                    g = _dual(lam, Rx, Ry, vx, vy, K, dt, c, u_max, eps, grad, neg_h, u, True)
                # The commands at λ and their f_K.
                g = _dual(lam, Rx, Ry, vx, vy, K, dt, c, u_max, eps, grad, neg_h, u, False)
                rx, ry, sx, sy = Rx, Ry, vx, vy
                for j in range(K):
                    a = dt * dt * (K - j - 0.5)
                    rx -= a * u[j, 0]
                    ry -= a * u[j, 1]
                    sx -= dt * u[j, 0]
                    sy -= dt * u[j, 1]
                f_k = rx * rx + ry * ry + (sx * sx + sy * sy) / c
                if f_k < up:
                    up = f_k
                    commands[p, :K] = u[:K]
                    commands[p, K:] = 0.0
                lo = max(lo, g - eps * K * u_max * u_max)
                if up - lo <= tol or (has_level and (up < level or lo >= level)):
                    break
            upper[p] = up
            lower[p] = min(lo, up)
            lams[p] = lam
        return upper, lower, commands, lams


def solve_compiled(r: np.ndarray, v: np.ndarray, horizon: np.ndarray, dt: float, c: float,
                   u_max: float, level: float | None, tol: float, steps: int, width: int,
                   schedule: tuple[float, ...]):
    """(upper, lower, commands, multipliers) as :func:`intercept.solve` computes them."""
    return _solve_kernel(np.ascontiguousarray(r, dtype=np.float64),
                         np.ascontiguousarray(v, dtype=np.float64),
                         np.ascontiguousarray(horizon, dtype=np.int64), float(dt), float(c),
                         float(u_max), 0.0 if level is None else float(level),
                         level is not None, float(tol), int(steps),
                         np.asarray(schedule, dtype=np.float64), int(width))
