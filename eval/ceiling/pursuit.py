"""Ceilings of the pursuit tasks, per episode: the best return any policy can get, and the
Replanner's.

Two bounds (:data:`PURSUIT_BOUNDS`):

- ``"known-manoeuvre"``: the optimum of the episode's return over all command sequences, knowing
  the target's future trajectory exactly (the scripted target does not react to the pursuer, so
  its trajectory is read from the environment seeded like the episode). No policy, which sees
  only its measurements, can beat it: an upper bound on the return (for pursuit-tracking, a
  lower bound on J, where lower is better). The optimal command sequence is replayed in the
  environment with the episode's seed, and what it gets is reported beside the optimum.
- ``"replanner"``: the :class:`~mozzie_baselines.pursuit_planner.Replanner` played on the
  episode (no bound; ``"bound"`` is NaN).

The problem (the environment's own, ``mozzie_envs.pursuit.batch``): the pursuer's inertial
command u_j, constant over step j, moves it by the zero-order hold of (A1), so its offset from
the free motion after k steps is y_k = Σ_{j<k} (k − j − ½) dt² u_j, and the range to the target
is ‖c_k − y_k‖ with c_k the target's position minus the pursuer's free motion.

*Intercept tasks.* Capture at step K (the first close encounter r_K < r0 of (A4)) returns
R − C_K with C_K = Σ_{j<K} (w_E ‖u_j‖² + w_r r_j²) dt. For a fixed K, maximising it subject to
‖c_K − y_K‖ ≤ r0 (and, with a motor limit, ‖u_j‖ ≤ ū_P) is a convex programme; dropping the
condition that no encounter comes earlier only relaxes it, and an optimum of the relaxation that
meets the target earlier ends the episode earlier at no more cost, so the best relaxed value over
K is the episode's optimum and its replay attains it. A plan that never captures returns ≤ 0,
below any capture that returns more than 0 (every optimum here does).

- Without a motor limit the fixed-K problem is a quadratic programme with one ball constraint,
  solved in closed form for every K at once: a Kalman filter (the dual of the least-squares
  plan) with measurements c_j of noise variance 1/(2 w_r dt) and process noise 1/(2 w_E dt) on
  u gives the unconstrained optimum J0_K = Σ_{j<K} ν_j²/(2S_j) (the innovations ν_j of
  variance S_j), its terminal miss e_K = c_K − ŷ_{K|K−1} and reach s_K = 2 Var(y_K | c_{<K}), and
  C_K = J0_K + (‖e_K‖ − r0)₊²/s_K. The optimal commands of the best K come from the dense
  normal equations (:func:`scipy.linalg.solve`); tolerance: floating point (the replay agrees to
  about 1e-9).
- With a motor limit (pursuit-noisy) it is a second-order cone programme, solved by Clarabel
  (an interior-point conic solver) for each K, best first in the order of the unlimited bound
  C_K (a relaxation), stopping when that bound exceeds the best limited cost found: every K
  left can only cost more, or until a budget of programmes is spent: the bound is then the
  relaxation's best over the K left (still an upper bound) and the episode is ``undecided``.
  Tolerance: Clarabel's duality gap and feasibility, 1e-8.

*Tracking (pursuit-tracking).* J = Σ_k r_k² dt over the whole horizon under ‖u_j‖ ≤ ū_P: one
second-order cone programme, solved by Clarabel.

The measurement noise of the noisy tasks does not enter: the bound knows the true state.
Chunks are pure functions of their arguments (they build their environments from the task id
and the seeds), so that a caller can run them on workers and cache them.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp

from mozzie_envs.core.los import inertial_to_los
from mozzie_envs.pursuit.batch import PURSUER, TARGET, PursuitBatch
from mozzie_envs.pursuit.config import PursuitConfig

#: The bounds :func:`pursuit_chunk` computes.
PURSUIT_BOUNDS = ("known-manoeuvre", "replanner")
#: Targets whose trajectory does not depend on the pursuer, so that it can be known ahead.
OPEN_LOOP_TARGETS = ("sinusoid", "constant_velocity", "random")
#: Clarabel's tolerances (absolute and relative duality gap, feasibility).
SOCP_TOLERANCE = 1e-8
#: The exact (closed-form) solutions' tolerance: the replay must agree to this.
EXACT_TOLERANCE = 1e-7
#: Cone programmes per episode of the limited intercept scan, and its first coarse grid of
#: capture steps (every COARSE_STEP steps over COARSE_SPAN after the relaxation's best).
SOCP_BUDGET = 40
COARSE_STEP, COARSE_SPAN = 20, 300
#: How closely a replay must attain the optimum it replays (relative, at least 1 absolute).
REPLAY_TOLERANCE = 1e-6
#: A plan aims this far inside r0, since the close encounter is the strict r < r0.
AIM_MARGIN = 1e-9


# ------------------------------------------------------------------------------ the episode
def target_course(config: PursuitConfig, seeds: list[int]) -> dict[str, np.ndarray]:
    """The target's course of each episode and the pursuer's initial state, read from the
    environment seeded ``seeds`` (the pursuer commanding nothing; the target ignores it).

    Returns ``free``: c_k, the target's position minus the pursuer's free motion, (n, T+1, 2),
    k = 0 … T (T = max_steps).
    """
    if config.target not in OPEN_LOOP_TARGETS:
        raise ValueError(f"target={config.target!r} must be one of {OPEN_LOOP_TARGETS} for the "
                         "known-manoeuvre bound (a target that reacts to the pursuer has no "
                         "trajectory to know ahead)")
    n, T = len(seeds), config.max_steps
    batch = PursuitBatch(config, n)
    batch.reset(seed=list(seeds))
    start, velocity = batch.pos[:, PURSUER].copy(), batch.vel[:, PURSUER].copy()
    course = np.empty((n, T + 1, 2))
    course[:, 0] = batch.pos[:, TARGET]
    zero = np.zeros((n, 2))
    for k in range(1, T + 1):
        batch.step(zero)
        course[:, k] = batch.pos[:, TARGET]
    steps = np.arange(T + 1) * config.dt
    free = course - start[:, None] - steps[None, :, None] * velocity[:, None]
    return {"free": free}


def offset_matrix(K: int, dt: float) -> np.ndarray:
    """Y with y_k = (Y u)_k, k = 0 … K: the offsets of the zero-order hold, Y[k, j] =
    (k − j − ½) dt² for j < k."""
    k = np.arange(K + 1)[:, None]
    j = np.arange(K)[None, :]
    return np.where(j < k, (k - j - 0.5) * dt * dt, 0.0)


def replay(config: PursuitConfig, seeds: list[int], commands: np.ndarray) -> dict[str, np.ndarray]:
    """Play inertial command sequences (n, T, 2) in the environment seeded ``seeds`` (through
    the pursuer's action: LOS components over ``command_limit``); see :func:`play`."""
    return play(config, seeds, lambda batch, obs, k: inertial_to_los(commands[:, k], batch.e_r)
                / config.command_limit)


def play(config: PursuitConfig, seeds: list[int], act) -> dict[str, np.ndarray]:
    """Run the environments seeded ``seeds`` to the end of their episodes, the pursuer's action
    at step k being ``act(batch, pursuer_obs, k)``; returns each episode's ``return`` and its
    metrics (``batch.metrics`` names: J, T_cap, captured, E_tot, …) read at its last step."""
    n = len(seeds)
    batch = PursuitBatch(config, n)
    obs = batch.reset(seed=list(seeds))
    returns = np.zeros(n)
    done = np.zeros(n, bool)
    final = {name: values.copy() for name, values in batch.metrics.items()}
    for k in range(config.max_steps):
        result = batch.step(act(batch, obs[:, PURSUER], k))
        obs = result.obs
        returns += np.where(done, 0.0, result.reward[:, PURSUER])
        newly = (result.terminated | result.truncated) & ~done
        for name, values in batch.metrics.items():
            final[name] = np.where(newly, values, final[name])
        done |= newly
        if done.all():
            break
    return {"return": returns, **final}


# ------------------------------------------------------------------ intercept, no motor limit
def intercept_costs(free: np.ndarray, dt: float, energy_weight: float | np.ndarray,
                    range_weight: float, aim: float) -> dict[str, np.ndarray]:
    """C_K for every capture step K = 1 … T of each episode (n, T+1, 2) by the Kalman filter of
    the module docstring; returns ``cost`` (n, T+1) (column 0 is +inf), ``free_cost`` J0_K
    (the unconstrained optimum, a lower bound of C_K), ``miss`` e_K (n, T+1, 2) and ``reach``
    s_K (T+1,). ``energy_weight`` may vary with the step (an array of T+1 weights, the last
    unused): the Lagrangian bounds of the limited scan."""
    n, T1, _ = free.shape
    measurement = 1.0 / (2.0 * range_weight * dt)
    weights = np.broadcast_to(np.asarray(energy_weight, float), (T1,))
    F = np.array([[1.0, dt], [0.0, 1.0]])
    G = np.array([0.5 * dt * dt, dt])
    GG = np.outer(G, G)
    mean = np.zeros((n, 2, 2))  # [episode, axis, (offset, rate)]
    P = np.zeros((2, 2))  # the pursuer starts on its free motion: no uncertainty
    free_cost = np.zeros((n, T1))
    miss = np.zeros((n, T1, 2))
    reach = np.zeros(T1)
    total = np.zeros(n)
    for k in range(T1):
        innovation = free[:, k] - mean[:, :, 0]
        miss[:, k] = innovation
        reach[k] = 2.0 * P[0, 0]
        free_cost[:, k] = total
        S = P[0, 0] + measurement
        total = total + np.einsum("na,na->n", innovation, innovation) / (2.0 * S)
        gain = P[:, 0] / S
        mean = mean + innovation[:, :, None] * gain[None, None, :]
        P = P - np.outer(gain, P[0])
        mean = np.einsum("ij,naj->nai", F, mean)
        P = F @ P @ F.T + GG / (2.0 * weights[k] * dt)
    distance = np.sqrt(np.einsum("nka,nka->nk", miss, miss))
    with np.errstate(divide="ignore", invalid="ignore"):
        cost = free_cost + np.maximum(distance - aim, 0.0) ** 2 / reach[None, :]
    cost[:, 0] = np.inf
    return {"cost": cost, "free_cost": free_cost, "miss": miss, "reach": reach}


def intercept_commands(free: np.ndarray, K: int, dt: float, energy_weight: float,
                       range_weight: float, aim: float) -> np.ndarray:
    """The optimal inertial commands (K, 2) of capture at step K for one episode's c (T+1, 2):
    the normal equations A U = b (A = w_E dt I + w_r dt YᵀY over k < K) and the ball's
    correction along A⁻¹g (g = row K of Y), by :func:`scipy.linalg.solve`."""
    Y = offset_matrix(K, dt)
    Yk, g = Y[:K], Y[K]
    q, r = range_weight * dt, energy_weight * dt
    A = r * np.eye(K) + q * Yk.T @ Yk
    rhs = np.column_stack([q * Yk.T @ free[:K], g])
    sol = scipy.linalg.solve(A, rhs, assume_a="pos")
    base, h = sol[:, :2], sol[:, 2]
    miss = free[K] - g @ base
    distance = math.hypot(*miss)
    if distance <= aim:
        return base
    return base + np.outer(h, miss) * ((1.0 - aim / distance) / (g @ h))


def plan_cost(free: np.ndarray, commands: np.ndarray, dt: float, energy_weight: float,
              range_weight: float) -> float:
    """C_K of inertial commands (K, 2) against c (T+1, 2): the energy and range terms."""
    K = commands.shape[0]
    rel = free[:K] - offset_matrix(K, dt)[:K] @ commands
    return float(dt * (energy_weight * np.sum(commands**2) + range_weight * np.sum(rel**2)))


# ---------------------------------------------------------------- with a motor limit (SOCP)
def _clarabel():
    """The conic solver, imported when a bound with a motor limit needs it."""
    try:
        import clarabel
    except ImportError as err:  # an optional dependency: only these bounds need it
        raise ImportError("the known-manoeuvre bound with a motor limit (accel_limit) needs "
                          "the conic solver Clarabel: pip install 'mozzie-envs[ceiling]'") from err
    return clarabel


def _plan_problem(free: np.ndarray, K: int, dt: float, energy_weight: float,
                  range_weight: float):
    """The quadratic objective ½xᵀPx + linᵀx and the dynamics A_eq x = 0 of a plan of K steps
    over x = [u_0…u_{K−1}, y_1…y_K, w_1…w_K]; also the offsets of the u and y blocks."""
    nu = 2 * K
    iu, iy, iw = 0, nu, 2 * nu  # offsets of the three blocks
    nvar = 3 * nu
    q, r = range_weight * dt, energy_weight * dt
    # Objective ½xᵀPx + pᵀx: 2r on u, 2q on y_k for 1 ≤ k < K; linear −2q c_k on those y_k.
    diag = np.zeros(nvar)
    diag[iu:iu + nu] = 2.0 * r
    diag[iy:iy + 2 * (K - 1)] = 2.0 * q
    lin = np.zeros(nvar)
    lin[iy:iy + 2 * (K - 1)] = -2.0 * q * free[1:K].ravel()
    keep = diag > 0
    P = sp.csc_matrix((diag[keep], (np.flatnonzero(keep), np.flatnonzero(keep))),
                      shape=(nvar, nvar))
    # Dynamics, per step j and axis a: y_{j+1} − y_j − dt w_j − ½dt² u_j = 0,
    # w_{j+1} − w_j − dt u_j = 0 (y_0 = w_0 = 0).
    rows, cols, vals = [], [], []
    j = np.repeat(np.arange(K), 2)
    a = np.tile(np.arange(2), K)
    pos_row = 2 * j + a
    vel_row = nu + 2 * j + a

    def add(row, col, val, mask=None):
        if mask is not None:
            row, col, val = row[mask], col[mask], val[mask] if np.ndim(val) else val
        rows.append(row)
        cols.append(col)
        vals.append(np.broadcast_to(val, row.shape).astype(float))

    nxt = 2 * j + a  # index of y_{j+1} / w_{j+1} within its block
    prev = 2 * (j - 1) + a  # y_j / w_j, for j ≥ 1
    later = j >= 1
    add(pos_row, iy + nxt, 1.0)
    add(pos_row, iy + prev, -1.0, later)
    add(pos_row, iw + prev, -dt, later)
    add(pos_row, iu + 2 * j + a, -0.5 * dt * dt)
    add(vel_row, iw + nxt, 1.0)
    add(vel_row, iw + prev, -1.0, later)
    add(vel_row, iu + 2 * j + a, -dt)
    n_eq = 2 * nu
    A_eq = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(n_eq, nvar))
    return P, lin, A_eq, iu, iy


def limited_plan(free: np.ndarray, K: int, dt: float, energy_weight: float,
                 range_weight: float, accel_limit: float,
                 aim: float | None) -> dict[str, Any]:
    """The optimal plan of K steps under ‖u_j‖ ≤ ū_P, by Clarabel.

    Minimises Σ_{k<K} (w_r ‖c_k − y_k‖² + w_E ‖u_k‖²) dt, with ‖c_K − y_K‖ ≤ ``aim`` unless
    ``aim`` is None (tracking: no terminal condition). Variables [u_0…u_{K−1}, y_1…y_K,
    w_1…w_K] (commands, offsets, offset rates), the zero-order hold as equalities (sparse, so
    the solve is linear in K). Returns ``status`` ("Solved", "PrimalInfeasible", …), ``cost``
    (the optimum, constant term included), ``commands`` (K, 2) and ``solved`` (bool: converged
    to :data:`SOCP_TOLERANCE`).
    """
    clarabel = _clarabel()
    P, lin, A_eq, iu, iy = _plan_problem(free, K, dt, energy_weight, range_weight)
    nu, nvar, n_eq = 2 * K, P.shape[0], A_eq.shape[0]
    q = range_weight * dt
    A_rows = [A_eq]
    b_parts = [np.zeros(n_eq)]
    cones = [clarabel.ZeroConeT(n_eq)]
    # ‖u_j‖ ≤ ū_P: s = (ū_P, u_j) in the second-order cone, s = b − Ax.
    soc_rows = np.arange(3 * K).reshape(K, 3)
    r_idx = np.concatenate([soc_rows[:, 1], soc_rows[:, 2]])
    c_idx = np.concatenate([iu + 2 * np.arange(K), iu + 2 * np.arange(K) + 1])
    A_rows.append(sp.csc_matrix((-np.ones(2 * K), (r_idx, c_idx)), shape=(3 * K, nvar)))
    b_soc = np.zeros((K, 3))
    b_soc[:, 0] = accel_limit
    b_parts.append(b_soc.ravel())
    cones += [clarabel.SecondOrderConeT(3)] * K
    if aim is not None:
        # ‖c_K − y_K‖ ≤ aim: s = (aim, c_K − y_K).
        yK = iy + 2 * (K - 1) + np.arange(2)
        A_rows.append(sp.csc_matrix((np.ones(2), ([1, 2], yK)), shape=(3, nvar)))
        b_parts.append(np.array([aim, *free[K]]))
        cones.append(clarabel.SecondOrderConeT(3))
    A = sp.vstack(A_rows, format="csc")
    b = np.concatenate(b_parts)
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = SOCP_TOLERANCE
    settings.max_iter = 200
    solution = clarabel.DefaultSolver(sp.triu(P, format="csc"), lin, A, b, cones,
                                      settings).solve()
    status = str(solution.status).split(".")[-1]
    commands = np.asarray(solution.x[iu:iu + nu]).reshape(K, 2)
    cost = float(solution.obj_val) + q * float(np.sum(free[:K] ** 2))
    # The cone duals z = (z0, z1, z2) of ‖u_j‖ ≤ ū_P as multipliers μ_j = z0/(2ū_P) of the
    # squared constraint ‖u_j‖² ≤ ū_P² (any μ ≥ 0 gives a Lagrangian bound).
    z = np.asarray(solution.z)
    multipliers = np.maximum(z[n_eq:n_eq + 3 * K:3], 0.0) / (2.0 * accel_limit)
    return {"status": status, "cost": cost, "commands": commands,
            "solved": status == "Solved", "multipliers": multipliers}


# ---------------------------------------------------------------------------------- chunks
def pursuit_chunk(task_id: str, bound: str, seeds: list[int]) -> dict[str, list]:
    """The ``bound`` (one of :data:`PURSUIT_BOUNDS`) of task ``task_id`` on the episodes seeded
    ``seeds``: per episode ``bound`` (the optimum; NaN for "replanner"), ``achieved`` (the
    task's metric, the return or J, obtained in the environment), ``undecided`` (the optimum is
    not certified to :data:`SOCP_TOLERANCE` / :data:`EXACT_TOLERANCE`), ``tolerance``,
    ``captured``, ``capture_time`` (s; NaN without capture) and ``energy`` (E_tot of the
    commands). A pure function of its arguments."""
    from mozzie_envs.tasks import get_task

    if bound not in PURSUIT_BOUNDS:
        raise ValueError(f"bound={bound!r} must be one of {PURSUIT_BOUNDS}")
    seeds = [int(s) for s in seeds]
    if not seeds:
        raise ValueError("seeds=[] must name at least one episode")
    task = get_task(task_id)
    if task.family != "pursuit":
        raise ValueError(f"task_id={task_id!r} must be a pursuit task (family 'pursuit'), "
                         f"not {task.family!r}")
    config = task.config
    if bound == "replanner":
        return _replanner_chunk(task, seeds)
    require_known = config.delay == 0 and (config.accel_limit is None
                                           or config.saturation == "norm")
    if not require_known:
        raise ValueError(f"task_id={task_id!r}: the known-manoeuvre bound needs latency 0 and "
                         "norm saturation")
    free = target_course(config, seeds)["free"]
    if config.mode == "tracking":
        return _tracking_chunk(config, seeds, free)
    if config.accel_limit is None:
        return _intercept_chunk(config, seeds, free)
    return _limited_intercept_chunk(config, seeds, free)


def _outcome(config: PursuitConfig, seeds: list[int], commands: np.ndarray, bound: np.ndarray,
             undecided: np.ndarray, tolerance: float) -> dict[str, list]:
    """Replay the optimal commands and gather the chunk's lists."""
    played = replay(config, seeds, commands)
    metric = played["J"] if config.mode == "tracking" else played["return"]
    # A replay that does not attain the optimum (to the solver's tolerance, scaled by the
    # size of the objective) leaves it uncertified.
    off = np.abs(metric - bound) > REPLAY_TOLERANCE * np.maximum(1.0, np.abs(bound))
    return _lists(bound, metric, undecided | off, tolerance, played)


def _lists(bound, achieved, undecided, tolerance, metrics) -> dict[str, list]:
    captured = np.asarray(metrics["captured"], bool)
    return {"bound": [float(v) for v in bound], "achieved": [float(v) for v in achieved],
            "undecided": [bool(v) for v in undecided],
            "tolerance": [float(tolerance)] * len(captured),
            "captured": [bool(v) for v in captured],
            "capture_time": [float(t) if c else math.nan
                             for t, c in zip(metrics["T_cap"], captured, strict=True)],
            "energy": [float(v) for v in metrics["E_tot"]]}


def _intercept_chunk(config: PursuitConfig, seeds: list[int], free: np.ndarray):
    """No motor limit: the closed form over every K, then the dense solve of the best."""
    dt, wE, wr = config.dt, config.energy_weight, config.range_weight
    aim = config.capture_radius - AIM_MARGIN
    costs = intercept_costs(free, dt, wE, wr, config.capture_radius)["cost"]
    best = np.argmin(costs, axis=1)
    value = config.capture_reward - costs[np.arange(len(seeds)), best]
    commands = np.zeros((len(seeds), config.max_steps, 2))
    for i, K in enumerate(best):
        commands[i, :K] = intercept_commands(free[i], int(K), dt, wE, wr, aim)
    out = _outcome(config, seeds, commands, value, np.zeros(len(seeds), bool), EXACT_TOLERANCE)
    # Not certified: a plan that would need more than the command range (the relaxation is
    # then not attained), a replay that disagrees, or no capture worth more than none (≤ 0).
    limit = config.command_limit
    too_big = np.abs(commands).max(axis=(1, 2)) > limit / math.sqrt(2.0)
    off = np.abs(np.asarray(out["achieved"]) - value) > EXACT_TOLERANCE
    out["undecided"] = [bool(v) for v in (too_big | off | (value <= 0))]
    return out


def _limited_intercept_chunk(config: PursuitConfig, seeds: list[int], free: np.ndarray):
    """A motor limit: branch and bound over K with Clarabel.

    Every K has a lower bound on its limited cost: the unlimited C_K (a relaxation), tightened
    after each solved programme by the Lagrangian bound of its multipliers μ_j of ‖u_j‖² ≤ ū²
    (C_K with the energy weights w_E + μ_j/dt, less ū² Σ_{j<K} μ_j; weak duality, for all K at
    once by the Kalman filter). A coarse grid of K comes first (for a good incumbent), then the K
    of least lower bound, until that bound reaches the best cost found (every K left can only
    cost more) or :data:`SOCP_BUDGET` programmes are spent. The bound reported is then the
    larger of the best value found and the best lower bound left: still an upper bound on the
    return, and the episode is ``undecided`` when the two differ.
    """
    dt, wE, wr, ubar = config.dt, config.energy_weight, config.range_weight, config.accel_limit
    r0, T = config.capture_radius, config.max_steps
    aim = r0 * (1.0 - 1e-7)
    relaxed = intercept_costs(free, dt, wE, wr, r0)["cost"]
    n = len(seeds)
    value = np.full(n, math.nan)
    found = np.full(n, -math.inf)
    undecided = np.zeros(n, bool)
    commands = np.zeros((n, T, 2))
    for i in range(n):
        lower = relaxed[i].copy()
        best_cost, best_plan, unresolved = math.inf, None, False
        start = int(np.argmin(lower))
        grid = list(range(start, min(start + COARSE_SPAN, T) + 1, COARSE_STEP))
        untried = np.ones(T + 1, bool)
        untried[0] = False
        for _ in range(SOCP_BUDGET):
            while grid and not (untried[grid[0]] and lower[grid[0]] < best_cost):
                grid.pop(0)
            K = grid.pop(0) if grid else int(np.argmin(np.where(untried, lower, np.inf)))
            if not lower[K] < best_cost:
                break  # every K left costs at least its lower bound, ≥ the best found
            untried[K] = False
            plan = limited_plan(free[i], K, dt, wE, wr, ubar, aim)
            if plan["solved"]:
                if plan["cost"] < best_cost:
                    best_cost, best_plan = plan["cost"], plan
                mu = np.zeros(T + 1)
                mu[:K] = plan["multipliers"]
                dual = intercept_costs(free[i:i + 1], dt, wE + mu / dt, wr, r0)["cost"][0]
                spent = ubar**2 * np.concatenate([[0.0], np.cumsum(mu[:T])])
                lower = np.maximum(lower, dual - spent)
            elif plan["status"] not in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
                unresolved = True
        floor = float(np.min(lower[untried], initial=math.inf))
        if best_plan is not None:
            K = best_plan["commands"].shape[0]
            commands[i, :K] = saturate_commands(best_plan["commands"], ubar)
            found[i] = config.capture_reward - best_cost
        value[i] = config.capture_reward - min(best_cost, floor)
        undecided[i] = (unresolved or best_plan is None or not found[i] > 0
                        or floor < best_cost)
    out = _outcome(config, seeds, commands, value, undecided, SOCP_TOLERANCE)
    # Where the scan stopped early the replay attains the best plan found, not the bound.
    off = np.abs(np.asarray(out["achieved"]) - found) > REPLAY_TOLERANCE * np.abs(found)
    out["undecided"] = [bool(v) for v in (undecided | off)]
    return out


def _tracking_chunk(config: PursuitConfig, seeds: list[int], free: np.ndarray):
    """J over the horizon, a single second-order cone programme per episode."""
    ubar = math.inf if config.accel_limit is None else config.accel_limit
    n, T = len(seeds), config.max_steps
    value = np.full(n, math.nan)
    undecided = np.zeros(n, bool)
    commands = np.zeros((n, T, 2))
    for i in range(n):
        # J = Σ r² dt is the plan cost with w_r = 1 and no energy term.
        # Without a motor limit the command box (per LOS component) lies inside this ball.
        limit = min(ubar, config.command_limit * math.sqrt(2.0))
        plan = limited_plan(free[i], T, config.dt, 0.0, 1.0, limit, None)
        commands[i] = saturate_commands(plan["commands"], ubar)
        value[i] = plan["cost"]
        undecided[i] = not plan["solved"]
    return _outcome(config, seeds, commands, value, undecided, SOCP_TOLERANCE)


def saturate_commands(commands: np.ndarray, limit: float) -> np.ndarray:
    """Commands scaled onto ‖u‖ ≤ limit where the solver left them a hair above it (its
    tolerance), so that the replay is charged for the command the motor applies."""
    norm = np.linalg.norm(commands, axis=-1, keepdims=True)
    return commands * np.minimum(1.0, limit / np.maximum(norm, 1e-300))


def _replanner_chunk(task: Any, seeds: list[int]) -> dict[str, list]:
    """The Replanner on the episodes: its metric and outcomes (no bound)."""
    from mozzie_eval.benchmark.policies import task_policy

    config = task.config
    policy = task_policy("Replanner", "pursuer", task)
    policy.reset()
    played = play(config, seeds, lambda batch, obs, k: policy(obs))
    metric = played["J"] if config.mode == "tracking" else played["return"]
    n = len(seeds)
    return _lists(np.full(n, math.nan), metric, np.zeros(n, bool), 0.0, played)
