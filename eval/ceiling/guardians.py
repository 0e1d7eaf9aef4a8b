"""Ceilings of the guardian tasks, per episode: could any guardian have captured the intruder,
given what it knew and when, and does the planner that knows it capture it?

Three levels of knowledge (:data:`GUARDIAN_BOUNDS`), each a moment from which guardian i knows
the intruder's state (position and velocity, exactly; it flies straight, §5.1.2):

- ``"own-sight"``: its own first sight of the intruder (within ρ_s, A2) — what its observation
  gives it;
- ``"shared"``: the first sight by any guardian (every guardian told at once: more than the
  one-bit alert channel can carry, §5.3.5);
- ``"omniscient"``: the intruder's appearance (every guardian knows it from its first step in
  the area).

Before that moment a guardian flies the task's planner formation (the orbiting formation of
:class:`~mozzie_baselines.guardians.planner.Planner`, which uses nothing of the intruder), and
its commands take effect d steps later (the latency, §5.4.1). From then on it may fly anything
with ‖u‖ ≤ ū_P (5.19). The intruder is capturable in the episode when some guardian can bring the
capture certificate of Prop. 5.2 below its level, ‖r_K‖² + ‖v_K‖²/c < ρ_s² (the environment's
"energy" capture, §5.3.3), at some step K while the intruder is in the area: the convex problem of
:mod:`mozzie_baselines.guardians.intercept`, decided for every guardian and every step K of the
window, each answer certified by a primal plan (reachable) or a dual bound (out of reach). The
lock of A3 (the intruder within ρ_p first) is dropped, which only relaxes the problem; so the
fraction of capturable episodes is an upper bound on P_cap for every policy that knows what the
level says and flies the formation until then (and, for ``"omniscient"``, on every policy that
flies the formation before the intruder appears). Episodes no certificate decides (the solver's
gap straddles the level) are counted as capturable in the bound and reported as undecided.

"Achieved": the episode played in the environment by the planner given that knowledge — for
``"own-sight"`` the plain :class:`Planner` on its observations; for the others the same planner
whose observations carry the intruder (its true relative state, flagged "perceived, not
recognised", in the last neighbour slot) from the moment of the level on.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mozzie_baselines.guardians import intercept
from mozzie_baselines.guardians.planner import Planner
from mozzie_envs.core.dynamics import saturate_norm
from mozzie_envs.guardians.batch import GuardiansBatch
from mozzie_envs.guardians.layout import OWN_SIZE, PERCEIVED_INTRUDER, SLOT_SIZE
from mozzie_envs.tasks import Task, get_task

GUARDIAN_BOUNDS = ("own-sight", "shared", "omniscient")
#: Horizons decided per solver call (bounds memory: problems × the window's steps).
BATCH = 4096


#: The Planner's options where several intruders come (the game of §6.2.3): one chaser per
#: intruder, a plan dropped 0.1 s after its intruder is out of sight (captured by another),
#: intruders past O left to the guardians that hold them; without them the guardians that saw
#: the first intruder fly off after it and few of the next are caught (its docstring).
GAME_PLANNER_OPTIONS = "abandon_after=0.1,chasers=1,outgoing=0"


def planner_spec(task: Task) -> str:
    """The task's planner: :class:`Planner` on the formation of the task's tuned Orbiting (its
    orbit and pursuit gains), else on Orbiting's defaults; in a game with
    :data:`GAME_PLANNER_OPTIONS`."""
    spec = "Planner"
    for baseline in task.side().baselines:
        name, _, params = str(baseline).partition(":")
        if name.strip() == "Orbiting" and params:
            spec = f"Planner:{params}"
            break
    if task.family == "game":
        spec += ("," if ":" in spec else ":") + GAME_PLANNER_OPTIONS
    return spec


def make_planner(spec: str) -> Planner:
    """A :class:`Planner` from a spec ``Planner:key=value,...``."""
    from mozzie_eval.benchmark.policies import parse_spec

    name, kwargs = parse_spec(spec)
    if name != "Planner":
        raise ValueError(f"planner spec={spec!r} must name Planner")
    return Planner(**kwargs)


# ------------------------------------------------------------------------------ trajectories
def formation_run(config, seeds: list[int], planner: Planner) -> dict[str, np.ndarray]:
    """Every guardian flying the formation only, the intruder never chased: states after each
    step, (E, T + 1, N, 2) positions and velocities, presence (E, T + 1), and each guardian's
    first sight (E, N_P) (step index, −1 if never)."""
    planner = planner.bind(config)
    batch = GuardiansBatch(config, len(seeds))
    obs = batch.reset(seed=list(seeds))
    planner.reset(0)
    NP = config.n_guardians
    pos, vel, present, sight = [batch.pos.copy()], [batch.vel.copy()], [batch.present[:, 0]], []
    for _ in range(config.max_steps):
        sight.append(_sees(obs))
        view = planner._view(obs)
        acc = saturate_norm(planner._swarm(view, planner._memory), planner.accel_limit)
        res = batch.step(planner.to_action(acc, np.zeros(acc.shape[:-1], bool)))
        obs = res.obs
        pos.append(batch.pos.copy())
        vel.append(batch.vel.copy())
        present.append(batch.present[:, 0].copy())
        if (res.terminated | res.truncated).all():
            break
    sight.append(_sees(obs))
    seen = np.stack(sight, axis=1)  # (E, T + 1, N_P)
    first = np.where(seen.any(axis=1), np.argmax(seen, axis=1), -1)
    return {"pos": np.stack(pos, 1), "vel": np.stack(vel, 1), "present": np.stack(present, 1),
            "sight": first[:, :NP], "captured": batch.metrics()["captured"][:, 0]}


def _sees(obs: np.ndarray) -> np.ndarray:
    """(E, N_P): some slot of the guardian's observation holds an intruder (A2)."""
    K = (obs.shape[-1] - OWN_SIZE) // SLOT_SIZE
    slots = obs[..., OWN_SIZE:OWN_SIZE + SLOT_SIZE * K].reshape(obs.shape[:-1] + (K, SLOT_SIZE))
    return ((slots[..., 5] > 0.5 * PERCEIVED_INTRUDER) & (slots[..., 6] > 0.5)).any(axis=-1)


def knowledge_steps(run: dict[str, np.ndarray], bound: str) -> np.ndarray:
    """(E, N_P): the step from which each guardian knows the intruder (−1: never)."""
    sight = run["sight"]
    if bound == "own-sight":
        return sight
    if bound == "shared":
        first = np.where(sight >= 0, sight, np.iinfo(np.int64).max).min(axis=1)
        first = np.where(first == np.iinfo(np.int64).max, -1, first)
        return np.repeat(first[:, None], sight.shape[1], axis=1)
    if bound == "omniscient":
        appear = np.where(run["present"].any(axis=1), np.argmax(run["present"], axis=1), -1)
        return np.repeat(appear[:, None], sight.shape[1], axis=1)
    raise ValueError(f"bound={bound!r} must be one of {GUARDIAN_BOUNDS}")


# -------------------------------------------------------------------------------- the bound
def reachability(config, run: dict[str, np.ndarray], known: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per episode (E,): reachable (certified), undecided, and the largest solver gap of the
    answers used (m²)."""
    dt, d, NP = config.dt, config.delay, config.n_guardians
    c, u_max, level = config.certificate_gain, config.accel_limit, config.rho_s**2
    E, T1 = run["present"].shape
    present = run["present"]
    last = np.where(present.any(axis=1), T1 - 1 - np.argmax(present[:, ::-1], axis=1), -1)
    appear = np.where(present.any(axis=1), np.argmax(present, axis=1), T1)
    start = known + d  # the first step its own commands act on
    e, i = np.nonzero((known >= 0) & (start <= last[:, None]))
    k0 = start[e, i]
    r0 = run["pos"][e, k0, NP] - run["pos"][e, k0, i]
    v0 = run["vel"][e, k0, NP] - run["vel"][e, k0, i]
    lo = np.maximum(appear[e] - k0, 0)
    hi = last[e] - k0
    reachable = run["captured"].astype(bool).copy()  # the formation itself captured it
    undecided = np.zeros(E, bool)
    gap = np.zeros(E)
    # First the last step of each window (the certificate, once below its level, can be held
    # there: Prop. 5.2), then every step of the windows of the episodes still open.
    sol = intercept.solve(r0, v0, hi, dt, c, u_max, level=level)
    yes = sol.upper < level
    reachable[e[yes]] = True
    np.maximum.at(gap, e[yes], (sol.upper - sol.lower)[yes])
    open_pairs = np.flatnonzero(~reachable[e])
    if open_pairs.size:
        p, K = _window_steps(lo[open_pairs], hi[open_pairs])
        pair = open_pairs[p]
        keep = _screen(r0[pair], v0[pair], K, dt, c, u_max) < level
        pair, K = pair[keep], K[keep]
        out = np.ones(len(pair), bool)  # certified out of reach
        for s in range(0, len(pair), BATCH):
            part = slice(s, s + BATCH)
            sol = intercept.solve(r0[pair[part]], v0[pair[part]], K[part], dt, c, u_max,
                                  level=level)
            reachable[e[pair[part]][sol.upper < level]] = True
            out[part] = sol.lower >= level
            decided = (sol.upper < level) | (sol.lower >= level)
            np.maximum.at(gap, e[pair[part]][decided], (sol.upper - sol.lower)[decided])
        undecided[e[pair[~out]]] = True
    undecided &= ~reachable
    return reachable, undecided, gap


def _window_steps(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Every (pair, K) with lo ≤ K < hi (the last step is decided first)."""
    counts = np.maximum(hi - lo, 0)
    pair = np.repeat(np.arange(len(lo)), counts)
    offset = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    return pair, lo[pair] + offset


def _screen(r: np.ndarray, v: np.ndarray, K: np.ndarray, dt: float, c: float, u_max: float
            ) -> np.ndarray:
    """A closed-form lower bound on min f_K: the position alone cannot get nearer than the
    free miss less the farthest K steps of thrust carry it, ½ū_P(K dt)²; nor the velocity than
    its free value less ū_P K dt."""
    t = K * dt
    miss = np.linalg.norm(r + t[:, None] * v, axis=-1) - 0.5 * u_max * t * t
    slow = np.linalg.norm(v, axis=-1) - u_max * t
    return np.maximum(np.maximum(miss, 0.0) ** 2, np.maximum(slow, 0.0) ** 2 / c)


# ---------------------------------------------------------------------------- achieved
def play_with_knowledge(config, seeds: list[int], planner: Planner, known: np.ndarray | None
                        ) -> np.ndarray:
    """Play the episodes with the planner, its observations carrying the intruder from the
    steps ``known`` (E, N_P) on (None: its own observations only); returns captured (E,)."""
    planner = planner.bind(config)
    planner.reset(0)
    batch = GuardiansBatch(config, len(seeds))
    obs = batch.reset(seed=list(seeds))
    NP = config.n_guardians
    done = np.zeros(len(seeds), bool)
    captured = np.zeros(len(seeds), bool)
    while not done.all():
        if known is not None:
            obs = _inject(obs, batch, known, NP)
        res = batch.step(planner(obs))
        obs = res.obs
        newly = (res.terminated | res.truncated) & ~done
        captured[newly] = batch.metrics()["captured"][newly, 0]
        done |= newly
    return captured


def _inject(obs: np.ndarray, batch: GuardiansBatch, known: np.ndarray, NP: int) -> np.ndarray:
    """The observations with the intruder's true relative state in the last slot of every
    guardian that knows it now, does not see it itself and is still in the swarm."""
    K = (obs.shape[-1] - OWN_SIZE) // SLOT_SIZE
    if K == 0:
        return obs
    step = batch.steps[:, None]
    tell = ((known >= 0) & (step >= known) & batch.present[:, :1] & ~batch.retired
            & ~_sees(obs))
    if not tell.any():
        return obs
    obs = obs.copy()
    base = OWN_SIZE + SLOT_SIZE * (K - 1)
    r = batch.pos[:, NP:NP + 1] - batch.pos[:, :NP]
    v = batch.vel[:, NP:NP + 1] - batch.vel[:, :NP]
    slot = np.concatenate([r, v, np.zeros(r.shape[:-1] + (1,)),
                           np.full(r.shape[:-1] + (1,), PERCEIVED_INTRUDER),
                           np.ones(r.shape[:-1] + (1,))], axis=-1)
    obs[..., base:base + SLOT_SIZE] = np.where(tell[..., None], slot,
                                               obs[..., base:base + SLOT_SIZE])
    return obs


# ------------------------------------------------------------------------------------ chunks
def guardian_chunk(task_id: str, bound: str, seeds: list[int]) -> dict[str, list]:
    """The bound and the achieved capture of the episodes ``seeds`` of the guardian task
    ``task_id`` at knowledge level ``bound`` (:data:`GUARDIAN_BOUNDS`); a pure function of its
    arguments (cached and run on workers by ``mozzie-ceiling``)."""
    task = get_task(task_id)
    if task.family != "guardians":
        raise ValueError(f"task={task_id!r} is not a guardian task")
    if bound not in GUARDIAN_BOUNDS:
        raise ValueError(f"bound={bound!r} must be one of {GUARDIAN_BOUNDS}")
    config = task.config
    if config.n_intruders != 1 or config.intruders_accelerate:
        raise ValueError(f"task={task_id!r}: the ceilings assume one straight-flying intruder")
    spec = planner_spec(task)
    run = formation_run(config, seeds, make_planner(spec))
    known = knowledge_steps(run, bound)
    reachable, undecided, gap = reachability(config, run, known)
    achieved = play_with_knowledge(config, seeds, make_planner(spec),
                                   None if bound == "own-sight" else known)
    return {"bound": reachable.astype(float).tolist(), "undecided": undecided.tolist(),
            "tolerance": gap.tolist(), "achieved": achieved.astype(float).tolist(),
            "planner": [spec] * len(seeds)}


def describe() -> dict[str, Any]:
    """What the guardian bounds are, for the report."""
    return {"bounds": GUARDIAN_BOUNDS, "metric": "p_cap"}
