"""Planned intercepts: how close to a capture a guardian can bring a straight-flying intruder.

The problem (one guardian, one intruder flying at constant velocity, §5.1.2). Let r, v be the
intruder's position and velocity relative to the guardian (r_T/P, v_T/P) when the guardian's
commands start to act, and u_0 … u_{K−1} the guardian's accelerations over the next K steps of
length dt, each held over its step (zero-order hold, exact for (A1)) and bounded by
‖u_j‖ ≤ ū_P (5.19). After K steps

    r_K = r + K dt v − Σ_j a_j u_j,   a_j = dt² (K − j − ½),
    v_K = v − dt Σ_j u_j,

and the capture certificate of Prop. 5.2 (the environment's "energy" capture, §5.3.3) reads
V_K = ½‖r_K‖² + ‖v_K‖²/(2c) < ½ρ_s². :func:`solve` finds, for a batch of such problems, the
smallest f_K = ‖r_K‖² + ‖v_K‖²/c = 2V_K over the commands: a convex problem (a quadratic over
a product of discs), solved through its four-dimensional Lagrange dual

    g(λ) = λ_r·R + λ_v·v − ‖λ_r‖²/4 − c‖λ_v‖²/4 − ū_P Σ_j ‖a_j λ_r + dt λ_v‖,   R = r + K dt v,

(maximising over λ = (λ_r, λ_v) ∈ R⁴ and the commands separately: max_λ λ·z − ‖λ‖²/4 = ‖z‖²).
Every λ gives a lower bound g(λ) ≤ min f_K (weak duality) and the commands
u_j = ū_P (a_j λ_r + dt λ_v)/‖·‖ (the bang-bang law of Pontryagin's principle, the thrust along
a direction that turns linearly in time) an upper bound f_K(u) ≥ min f_K: so a problem is
*certified* reachable below a level L when f_K(u) < L and certified out of reach when g(λ) ≥ L.
Newton's method on g converges in a few steps from the no-thrust point; the gap f − g is
returned as the tolerance of each answer.

Why not a general solver: a sweep asks this question for every guardian, episode and horizon —
millions of small problems — and a batched Newton step on the four dual variables is one array
operation for all of them; the tests check the answers against SciPy's SLSQP on small instances.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from mozzie_baselines.guardians import intercept_kernel

#: Newton iterations of :func:`solve` (the dual is smooth and concave; 20 is ample).
NEWTON_STEPS = 20
#: ε (s⁴) of the regularised problem :func:`solve` runs Newton on: at most ε K ū_P² (2·10⁻⁵ m²
#: at K = 300, ū_P = 2.7) against capture levels of 0.25–1 m².
REGULARISATION = 1e-8
#: Gap upper − lower (m²) at which :func:`solve` leaves a problem.
TOLERANCE = 1e-6
#: The ε of the continuation's earlier stages (:func:`solve`), down to the final one.
CONTINUATION = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7)
#: Smallest ‖a_j λ_r + dt λ_v‖ the Newton step divides by.
_TINY = 1e-12


class InterceptSolution(NamedTuple):
    """The answers of :func:`solve`, each shaped like the batch (P,) (``commands``: (P, J, 2))."""

    upper: np.ndarray  # f_K of the commands below: min f_K ≤ upper
    lower: np.ndarray  # g(λ): min f_K ≥ lower (weak duality)
    commands: np.ndarray  # (P, J, 2) accelerations u_j (m/s², ‖u_j‖ ≤ ū_P; zero for j ≥ K)
    multipliers: np.ndarray  # (P, 4) λ = (λ_r, λ_v)


def horizon_weights(horizon: np.ndarray, dt: float, width: int) -> tuple[np.ndarray, np.ndarray]:
    """(a (P, J), active (P, J)): a_j = dt²(K − j − ½) for the steps j < K of each problem's
    horizon K (zero beyond it), J = ``width`` ≥ max K."""
    j = np.arange(width)
    horizon = np.asarray(horizon)[..., None]
    active = j < horizon
    return np.where(active, dt * dt * (horizon - j - 0.5), 0.0), active


def final_state(r: np.ndarray, v: np.ndarray, commands: np.ndarray, horizon: np.ndarray,
                dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(r_K, v_K) (P, 2) after the commands (P, J, 2) over each horizon K (the model above)."""
    a, active = horizon_weights(horizon, dt, commands.shape[-2])
    u = commands * active[..., None]
    r_k = r + (np.asarray(horizon)[..., None] * dt) * v - np.einsum("pj,pjd->pd", a, u)
    v_k = v - dt * u.sum(axis=-2)
    return r_k, v_k


def _dual(lam: np.ndarray, R: np.ndarray, v: np.ndarray, a: np.ndarray, active: np.ndarray,
          dt: float, c: float, u_max: float, eps: float, hessian: bool):
    """g_ε(λ), its gradient, (optionally) −∇²g_ε (P, 4, 4), and the minimising commands."""
    lr, lv = lam[..., :2], lam[..., 2:]
    w = a[..., None] * lr[..., None, :] + dt * lv[..., None, :]  # (P, J, 2)
    n = np.sqrt(np.einsum("pjd,pjd->pj", w, w))
    inside = n <= 2.0 * eps * u_max  # the quadratic region: u_j = w/(2ε), below ū_P
    scale = np.where(inside, 1.0 / (2.0 * eps), u_max / np.maximum(n, _TINY)) * active
    u = w * scale[..., None]  # argmin over ‖u‖ ≤ ū_P of ε‖u‖² − w·u
    h = np.where(inside, -n * n / (4.0 * eps), eps * u_max * u_max - u_max * n) * active
    g = (np.einsum("pd,pd->p", lr, R) + np.einsum("pd,pd->p", lv, v)
         - 0.25 * np.einsum("pd,pd->p", lr, lr) - 0.25 * c * np.einsum("pd,pd->p", lv, lv)
         + h.sum(axis=-1))
    grad = np.concatenate([R - 0.5 * lr - np.einsum("pj,pjd->pd", a, u),
                           v - 0.5 * c * lv - dt * u.sum(axis=-2)], axis=-1)
    if not hessian:
        return g, grad, None, u
    # −∇²g_ε = D + Σ_j A_jᵀ M_j A_j, A_j = [a_j I, dt I], M_j = α_j I + β_j e_j e_jᵀ:
    # α = 1/(2ε), β = 0 inside; α = ū/n, β = −ū/n on the boundary (e = w/n).
    alpha = scale
    beta = np.where(inside, 0.0, -scale)
    e = w / np.maximum(n, _TINY)[..., None]
    exx, exy, eyy = e[..., 0] ** 2, e[..., 0] * e[..., 1], e[..., 1] ** 2
    neg_h = np.zeros(lam.shape[:-1] + (4, 4))
    for (row, col), weight in (((0, 0), a * a), ((0, 2), dt * a), ((2, 2), dt * dt + 0 * a)):
        wa, wb = weight * alpha, weight * beta
        sa = wa.sum(-1)
        block = np.stack([np.stack([sa + (wb * exx).sum(-1), (wb * exy).sum(-1)], -1),
                          np.stack([(wb * exy).sum(-1), sa + (wb * eyy).sum(-1)], -1)], -2)
        neg_h[..., row:row + 2, col:col + 2] = block
        if row != col:
            neg_h[..., col:col + 2, row:row + 2] = np.swapaxes(block, -1, -2)
    neg_h += np.diag([0.5, 0.5, 0.5 * c, 0.5 * c])
    return g, grad, neg_h, u


def solve(r: np.ndarray, v: np.ndarray, horizon: np.ndarray, dt: float, c: float,
          u_max: float, level: float | None = None, tol: float = TOLERANCE,
          steps: int = NEWTON_STEPS, width: int | None = None,
          eps: float = REGULARISATION, continuation: tuple[float, ...] = CONTINUATION
          ) -> InterceptSolution:
    """min over ‖u_j‖ ≤ ū_P of f_K = ‖r_K‖² + ‖v_K‖²/c for a batch of problems.

    ``r``, ``v`` (P, 2): the relative state r_T/P, v_T/P when the commands start to act;
    ``horizon`` (P,) whole steps K ≥ 0 (K = 0: no command, f = ‖r‖² + ‖v‖²/c); ``dt``, ``c``
    (the certificate's gain, Prop. 5.2) and ``u_max`` = ū_P are shared. ``width``: the command
    array's J (default max K); ``continuation``: the ε of the stages before ``eps``. Returns
    certified bounds ``lower ≤ min f_K ≤ upper`` and the commands achieving ``upper``; see the
    module doc for the method. A problem is left once ``upper − lower ≤ tol``, or, with a
    ``level``, once it is decided: ``upper < level`` (reachable) or ``lower ≥ level`` (out of
    reach). Compiled (:mod:`intercept_kernel`) where numba is, the same method in NumPy else.

    Newton runs on the dual of f_K + ε Σ‖u_j‖² (ε in s⁴): strictly convex, so the commands are
    unique even where f_K = 0 is reachable with thrust to spare (then they are the least-energy
    intercept), and its dual is smooth. ε goes down from 10⁻³ to ``eps`` (continuation: where
    the thrust direction turns through a singular arc the dual of the unregularised problem has
    a kink that stalls Newton, and the smoother problem's answer is a close starting point);
    ``upper`` is the best f_K of the commands found, ``lower`` the best g_ε(λ) − ε K ū_P² (the
    most the ε term can add), so both bound min f_K itself.
    """
    r = np.asarray(r, dtype=float).reshape(-1, 2)
    v = np.asarray(v, dtype=float).reshape(-1, 2)
    horizon = np.asarray(horizon, dtype=np.int64).reshape(-1)
    if np.any(horizon < 0):
        raise ValueError(f"horizon={horizon.min()} must be >= 0 steps")
    width = int(max(horizon.max(initial=0), 1) if width is None else width)
    schedule = tuple(e for e in continuation if e > eps) + (eps,)
    if intercept_kernel.AVAILABLE and len(r):
        return InterceptSolution(*intercept_kernel.solve_compiled(
            r, v, horizon, dt, c, u_max, level, tol, steps, width, schedule))
    return _solve_numpy(r, v, horizon, dt, c, u_max, level, tol, steps, width, schedule)


def _solve_numpy(r, v, horizon, dt, c, u_max, level, tol, steps, width, schedule
                 ) -> InterceptSolution:
    """:func:`solve` in array operations over the batch (the reference of the compiled form)."""
    a, active = horizon_weights(horizon, dt, width)
    R = r + (horizon[:, None] * dt) * v
    # Start from the multipliers of the no-thrust optimum, λ = (2R, 2v/c).
    lam = np.concatenate([2.0 * R, 2.0 * v / c], axis=-1)
    upper = np.einsum("pd,pd->p", R, R) + np.einsum("pd,pd->p", v, v) / c  # no thrust
    lower = np.full(len(r), -np.inf)
    commands = np.zeros((len(r), width, 2))
    rows = np.arange(len(r))
    for stage in schedule:
        if rows.size == 0:
            break
        args = (R[rows], v[rows], a[rows], active[rows], dt, c, u_max, stage)
        lam[rows], g, u = _newton(lam[rows], args, steps)
        r_k, v_k = final_state(r[rows], v[rows], u, horizon[rows], dt)
        f = np.einsum("pd,pd->p", r_k, r_k) + np.einsum("pd,pd->p", v_k, v_k) / c
        better = f < upper[rows]
        upper[rows[better]], commands[rows[better]] = f[better], u[better]
        lower[rows] = np.maximum(lower[rows], g - stage * horizon[rows] * u_max**2)
        open_ = upper[rows] - lower[rows] > tol
        if level is not None:
            open_ &= (upper[rows] >= level) & (lower[rows] < level)
        rows = rows[open_]
    return InterceptSolution(upper, np.minimum(lower, upper), commands, lam)


def _newton(lam: np.ndarray, args: tuple, steps: int
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Damped Newton ascent on g_ε from ``lam``: (λ, g_ε(λ), the commands at λ)."""
    lam = lam.copy()
    g, grad, neg_h, u = _dual(lam, *args, True)
    todo = np.ones(len(g), bool)
    for _ in range(steps):
        rows = np.flatnonzero(todo)
        if rows.size == 0:
            break
        step = np.linalg.solve(neg_h[rows], grad[rows][..., None])[..., 0]
        # Newton's decrement ∇g·Δ: half of it is what the quadratic model still promises.
        flat = np.einsum("pd,pd->p", grad[rows], step) <= 1e-13 * np.maximum(1.0,
                                                                            np.abs(g[rows]))
        todo[rows[flat]] = False
        keep = ~flat
        rows, step = rows[keep], step[keep]
        if rows.size == 0:
            break
        sub = tuple(x[rows] if isinstance(x, np.ndarray) else x for x in args)
        best, best_g = lam[rows].copy(), g[rows].copy()
        _improve(best, best_g, [lam[rows] + f * step for f in (1.0, 0.5, 0.25)], sub)
        stuck = best_g <= g[rows]
        if stuck.any():
            # Where f_K = 0 is reachable, g is nearly conical about its maximum λ ≈ 0, and
            # Newton's steps from far overshoot it: shrink toward 0 by powers of ten instead.
            idx = np.flatnonzero(stuck)
            sub_stuck = tuple(x[idx] if isinstance(x, np.ndarray) else x for x in sub)
            b, bg = best[idx], best_g[idx]
            _improve(b, bg, [lam[rows[idx]] * 10.0**-k for k in (1, 2, 4, 8)], sub_stuck)
            best[idx], best_g[idx] = b, bg
        gained = best_g > g[rows] + 1e-15 * np.maximum(1.0, np.abs(g[rows]))
        lam[rows] = best
        g_new, grad_new, neg_h_new, u_new = _dual(best, *sub, True)
        g[rows], grad[rows], neg_h[rows], u[rows] = g_new, grad_new, neg_h_new, u_new
        todo[rows[~gained]] = False
    return lam, g, u


def _improve(best: np.ndarray, best_g: np.ndarray, trials: list[np.ndarray], args: tuple
             ) -> None:
    """Keep, row by row and in place, the trial point with the largest g_ε."""
    for trial in trials:
        g_try = _dual(trial, *args, False)[0]
        take = g_try > best_g
        best[take], best_g[take] = trial[take], g_try[take]


def predict(r: np.ndarray, v: np.ndarray, commands: np.ndarray, dt: float
            ) -> tuple[np.ndarray, np.ndarray]:
    """The relative state after the guardian's known commands (…, d, 2) in the order they act
    (the commands still in flight under a latency of d steps, §5.4.1): the same model."""
    d = commands.shape[-2]
    if d == 0:
        return np.asarray(r, float), np.asarray(v, float)
    a = dt * dt * (d - np.arange(d) - 0.5)
    r_d = r + (d * dt) * v - np.einsum("j,...jd->...d", a, commands)
    return r_d, v - dt * commands.sum(axis=-2)
