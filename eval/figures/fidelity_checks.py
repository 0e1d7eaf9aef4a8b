"""Three rows of the fidelity report (:mod:`mozzie_eval.figures.fidelity`): the benchmark tasks'
time step,
the P_align record of §5.3.1, and §3.5's alignment claim.

- ``tasks-dt``: every benchmark task of :data:`mozzie_envs.tasks.TASKS` is measured with its best
  tuned scripted baseline at the task's dt and at dt/2 on the same episodes (the protocol's seeds),
  and the side's metric must agree within :func:`dt_tolerance` (the paired difference's 95 %
  interval reaching within it of 0, as the report reads every "≈"). Where it does not, dt is
  halved again (up to :data:`MAX_REFINEMENTS` times) to find a dt that is converged; the task's
  own dt is never changed here. The cell :data:`DT_EXTRA_CELL` (random swarming K_r = 0.3 at
  Γ = 0.7) is measured the same way.
- ``p-align-5.6``: P_align is the ``aligned`` record of :mod:`mozzie_envs.guardians.batch` (some
  guardian's own first close encounter, < ρ_p, had ‖v_T/i‖ ≤ v0 of (5.6)). The record is recounted
  from the state the environment steps through (:class:`FirstEncounters`), under velocity
  alignment and in a control cell where aligned encounters happen, beside the distribution of
  the relative speed at each guardian's own first close encounter and at the capturer's.
- ``sec3.5-alignment``: success per pursuit (Definition 3.1) with alignment and without it, on the
  same swarms, at the project's parameters and at the variants of :data:`MATING_VARIANTS`, with
  the relative speed at the start of the pursuits that Props. 3.1–3.2 ((3.12), (3.15)) turn on.

Budgets follow the report's: the default plays each task's protocol episodes (``--quick``: its
``quick_episodes``), ``budget.trials`` episodes per P_align cell, and :data:`MATING_SWARMS` swarms.
Every simulation is cached in the report's cache under a key of what it depends on.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_envs.mosquito import MatingModelConfig, MatingSwarm
from mozzie_envs.tasks import TASKS, VALIDATION_OFFSET, Task, tuned_entries
from mozzie_eval.figures import fidelity_core as fid
from mozzie_eval.figures import fidelity_guardians
from mozzie_eval.figures.fidelity_core import Context

# ------------------------------------------------------------------ every task's dt is converged
#: The tolerance of a proportion metric (P_cap, p_couple) between dt and dt/2.
DT_TOL = 0.02
#: Halvings beyond dt/2 tried where a task is not converged, to find a dt that is.
MAX_REFINEMENTS = 2
#: The tasks measured (all of the suite, in its order).
DT_TASKS: tuple[str, ...] = tuple(TASKS)
#: The extra cell: (task whose configuration it takes, Γ, guardian spec). An independent check
#: found P_cap 0.237 at dt = 0.01 s against 0.168 at 0.02 s (z ≈ 2.3) there.
DT_EXTRA_CELL = ("guardians-gamma0.9", 0.7, "RandomSwarming:k_r=0.3")
#: Modules whose source a family's episodes depend on (beside the configuration and the spec).
FAMILY_CODE = {
    "pursuit": ("mozzie_envs.core", "mozzie_envs.pursuit", "mozzie_baselines.pursuit",
                "mozzie_eval.common.rollout", "mozzie_eval.benchmark.policies"),
    "guardians": ("mozzie_envs.core", "mozzie_envs.guardians", "mozzie_envs.analysis",
                  "mozzie_baselines.guardians", "mozzie_eval.common.sweep",
                  "mozzie_eval.benchmark.policies"),
    "game": ("mozzie_envs.core", "mozzie_envs.guardians", "mozzie_envs.analysis",
             "mozzie_baselines.guardians", "mozzie_eval.common.sweep",
             "mozzie_eval.figures.payoff_matrix",
             "mozzie_eval.benchmark.policies"),
    "mating": ("mozzie_envs.core", "mozzie_envs.mosquito", "mozzie_envs.swarm_analysis",
               "mozzie_baselines.mosquito", "mozzie_eval.common.sweep",
               "mozzie_eval.benchmark.policies"),
}


def dt_tolerance(task: Task, value: float) -> float:
    """How far the side's metric may move between dt and dt/2: 2 % of its range per episode.

    Proportions (``p_cap``, ``p_couple``): 0.02. ``return`` (pursuit): 0.02 of the capture reward,
    which bounds the return from above and dominates it, i.e. what a change of 0.02 in P_cap
    moves it by. ``J_G`` / ``J_I`` (6.1): 0.02 of N_T (1 + η), the range of Σ_i J_i with
    J_i ∈ [−η, 1]. ``J`` (∫r² dt) has no bounded range: 2 % of ``value``, its mean at the task's
    dt.
    """
    metric, cfg = task.metric, task.config
    if metric in ("p_cap", "p_couple"):
        return DT_TOL
    if metric == "return":
        return DT_TOL * cfg.capture_reward
    if metric in ("J_G", "J_I"):
        return DT_TOL * cfg.n_intruders * (1.0 + cfg.eta)
    if metric == "J":
        return DT_TOL * abs(value)
    raise ValueError(f"metric={metric!r} of task {task.id} has no dt tolerance (one of p_cap, "
                     "p_couple, return, J_G, J_I, J)")


def with_gamma(config: GuardiansConfig, gamma: float) -> GuardiansConfig:
    """``config`` with Γ of (5.2) set through v_T, as the sweeps build their cells
    (:meth:`GuardiansConfig.from_nondimensional`, α and the guardians kept)."""
    kept = {name: getattr(config, name) for name in config.field_names()
            if name not in ("intruder_speed", "rho_p", "n_guardians", "accel_limit", "rho_s")}
    return GuardiansConfig.from_nondimensional(gamma, config.alpha, config.n_guardians,
                                               config.accel_limit, config.rho_s, **kept)


def episode_values(task: Task, spec: str, episodes: int, seed: int, workers: int = 1
                   ) -> np.ndarray:
    """The side's metric of each episode t (seeded ``seed + t``) under the default side's
    scripted ``spec``, as :func:`mozzie_eval.benchmark.evaluate.evaluate` plays them: (episodes,)
    floats
    whose mean is its score (1.0 / 0.0 per episode for the proportions)."""
    from mozzie_eval.benchmark.policies import task_policy

    side, cfg = task.side(), task.config
    own = task_policy(spec, side.team, task)
    if task.family == "pursuit":
        from mozzie_eval.common.rollout import rollout

        res = rollout(cfg, own, num_envs=episodes, seed=seed)
        values = {"return": res.returns, "J": res.metrics["J"],
                  "p_cap": res.metrics["captured"]}[side.metric]
    elif task.family == "guardians":
        from mozzie_eval.benchmark.evaluate import CHUNK
        from mozzie_eval.common.sweep import capture_probability

        values = capture_probability(cfg, own, episodes, seed=seed, workers=workers,
                                     chunk=CHUNK).outcomes["captured"]
    elif task.family == "game":
        from mozzie_eval.benchmark.evaluate import CHUNK
        from mozzie_eval.figures.payoff_matrix import guardian_payoff, run_cells

        other = "intruders" if side.team == "guardians" else "guardians"
        theirs = task_policy(side.opponent, other, task)
        pair = (own, theirs) if side.team == "guardians" else (theirs, own)
        records = run_cells({("g", "i"): (cfg, *pair)}, episodes, seed, CHUNK, workers)["g", "i"]
        j_g = guardian_payoff(records)
        values = j_g if side.metric == "J_G" else -j_g
    elif task.family == "mating":
        from mozzie_eval.benchmark.evaluate import play_mating

        swarm, _ = play_mating(cfg, own, episodes, seed)
        values = swarm.male_coupled[:, :cfg.n_learners].any(axis=1)
    else:
        raise ValueError(f"task {task.id}: family={task.family!r} has no episode values")
    return np.asarray(values, float)


def _values(ctx: Context, task: Task, spec: str, episodes: int, seed: int) -> np.ndarray:
    """Cached :func:`episode_values`."""
    key = fid._key("episode_values", task.id, task.to_dict()["config"], spec, episodes, seed,
                   fid.code_version(FAMILY_CODE[task.family]))
    out = ctx.cache.get_or_run(key, lambda: {"values": episode_values(
        task, spec, episodes, seed, ctx.workers)})
    return np.asarray(out["values"], float)


def best_scripted(ctx: Context, task: Task) -> dict[str, Any]:
    """The default side's best tuned scripted baseline: the tuned spec with the best score on
    the validation episodes (``mozzie_envs/tuned_baselines.json``); a task with none tuned
    (``mating-swarm``) plays its side's baselines on the first ``quick_episodes`` validation
    episodes and takes the best."""
    side = task.side()
    sign = 1.0 if side.higher_is_better else -1.0
    tuned = [e for e in tuned_entries(task.id) if e.get("team") in (None, side.team)
             and "validation" in e]
    if tuned:
        best = max(tuned, key=lambda e: sign * e["validation"]["estimate"])
        return {"spec": str(best["spec"]), "validation": best["validation"]["estimate"],
                "chosen_by": "tuned, validation score"}
    seed = task.seed + VALIDATION_OFFSET + ctx.seed
    scores = {spec: float(_values(ctx, task, spec, task.quick_episodes, seed).mean())
              for spec in side.baselines}
    spec = max(scores, key=lambda s: sign * scores[s])
    return {"spec": spec, "validation": scores[spec],
            "chosen_by": f"side baselines on {task.quick_episodes} validation episodes"}


def paired_difference(before: np.ndarray, after: np.ndarray, tol: float) -> dict[str, Any]:
    """``after − before`` episode by episode: mean with its 95 % interval, and whether it is
    within ``tol`` (the interval reaches within ``tol`` of 0, the report's "≈")."""
    from mozzie_eval.figures.payoff_matrix import mean_interval

    d = mean_interval(np.asarray(after, float) - np.asarray(before, float))
    low, high = d["ci"]
    within = bool(math.isfinite(d["mean"]) and (low <= tol and high >= -tol
                                                 if math.isfinite(low) else abs(d["mean"]) <= tol))
    return {"mean": d["mean"], "ci": [float(low), float(high)], "within": within}


def converge(ctx: Context, task: Task, spec: str, episodes: int) -> dict[str, Any]:
    """The side's metric at dt and dt/2 (and, while two successive halvings disagree, up to
    :data:`MAX_REFINEMENTS` further halvings) on the same episodes; the paired differences."""
    seed = task.seed + ctx.seed
    dts = [task.config.dt, task.config.dt / 2]
    runs = [_values(ctx, task.with_config(dt=dt), spec, episodes, seed) for dt in dts]
    tol = dt_tolerance(task, float(runs[0].mean()))
    steps = [paired_difference(runs[0], runs[1], tol)]
    while not steps[-1]["within"] and len(dts) < 2 + MAX_REFINEMENTS:
        dts.append(dts[-1] / 2)
        runs.append(_values(ctx, task.with_config(dt=dts[-1]), spec, episodes, seed))
        steps.append(paired_difference(runs[-2], runs[-1], tol))
    return {"spec": spec, "metric": task.metric, "episodes": episodes, "tolerance": tol,
            "dt": dts, "means": [float(r.mean()) for r in runs], "steps": steps}


def dt_episodes(ctx: Context, task: Task) -> int:
    """The task's protocol episodes (``--quick``: its ``quick_episodes``)."""
    return task.quick_episodes if ctx.budget.name == "quick" else task.episodes


def measure_tasks_dt(ctx: Context) -> dict[str, Any]:
    """:func:`converge` for every task of :data:`DT_TASKS` with :func:`best_scripted`, and for
    :data:`DT_EXTRA_CELL`."""
    tasks = {}
    for name in DT_TASKS:
        task = TASKS[name]
        best = best_scripted(ctx, task)
        tasks[name] = {**converge(ctx, task, best["spec"], dt_episodes(ctx, task)),
                       "chosen_by": best["chosen_by"], "validation": best["validation"]}
    name, gamma, spec = DT_EXTRA_CELL
    base = TASKS[name]
    cell = dataclasses.replace(base, config=with_gamma(base.config, gamma))
    extra = {f"{spec} Γ={gamma:g} ({name}'s config)": converge(ctx, cell, spec,
                                                                dt_episodes(ctx, base))}
    return {"tasks": tasks, "extra": extra}


def _dt_line(name: str, row: dict[str, Any]) -> str:
    first = row["steps"][0]
    return (f"{name} [{row['spec']}] {row['metric']} {row['means'][0]:.4g} at dt = "
            f"{row['dt'][0]:g} → {row['means'][1]:.4g} at {row['dt'][1]:g} "
            f"(Δ {first['mean']:+.3g} [{first['ci'][0]:+.3g}, {first['ci'][1]:+.3g}], "
            f"tol ±{row['tolerance']:.3g})")


def _not_converged(name: str, row: dict[str, Any]) -> str:
    later = [(row["dt"][k], row["dt"][k + 1], s) for k, s in enumerate(row["steps"])][1:]
    text = ", ".join(f"{a:g} → {b:g}: {row['means'][k + 2]:.4g} (Δ {s['mean']:+.3g} "
                     f"[{s['ci'][0]:+.3g}, {s['ci'][1]:+.3g}])"
                     for k, (a, b, s) in enumerate(later))
    done = next((a for a, _, s in later if s["within"]), None)
    verdict = (f"converged at dt = {done:g} s, which agrees with its half" if done is not None
               else f"not converged by dt = {row['dt'][-2]:g} s against {row['dt'][-1]:g} s")
    return f"{name} is not converged at dt = {row['dt'][0]:g} s" + (
        f" (halving further: {text}; {verdict})" if later else "")


def judge_tasks_dt(data: dict[str, Any]) -> dict[str, Any]:
    """Held if every task and the extra cell agree between dt and dt/2 within their tolerance
    (:func:`paired_difference`); the reason names those that do not, with the dt at which the
    further halvings agree."""
    rows = {**data["tasks"], **data["extra"]}
    bad = [_not_converged(n, r) for n, r in rows.items() if not r["steps"][0]["within"]]
    measured = "; ".join(_dt_line(n, r) for n, r in rows.items())
    return fid.verdict(measured, "paired differences dt/2 − dt, mean ± 1.96 s/√n",
                       not bad, "; ".join(bad))


# --------------------------------------------------------------------------- P_align (5.6)
class FirstEncounters:
    """Recount of each guardian's own first close encounter (< ρ_p) with each intruder, from the
    state :func:`mozzie_eval.common.sweep.play_chunk` passes its ``observe`` after every step.

    Independent of the environment's booking: the distances and relative speeds are worked out
    from the positions and velocities, with the guardians still in the swarm and the intruders
    still in the game *before* the step's events (a guardian that meets aligned is captured and
    retired in the same step). ``speed`` (B, N_P, N_T) holds ‖v_T/i‖ at that encounter (NaN: none).
    """

    def __init__(self, config: GuardiansConfig, size: int):
        n_p, n_t = config.n_guardians, config.n_intruders
        self.rho_p = config.rho_p
        self.speed = np.full((size, n_p, n_t), np.nan)
        self._retired = np.zeros((size, n_p), bool)
        self._resolved = np.zeros((size, n_t), bool)

    def __call__(self, batch: Any, playing: np.ndarray) -> None:
        """Book the first encounters of this step (episodes still ``playing`` only)."""
        n_p = batch.n_guardians
        in_game = (batch.time[:, None] >= batch.appear_time) & ~self._resolved
        close = ((batch.dist[:, :, n_p:] < self.rho_p) & ~self._retired[..., None]
                 & in_game[:, None, :] & playing[:, None, None] & np.isnan(self.speed))
        b, i, j = np.nonzero(close)
        self.speed[b, i, j] = np.linalg.norm(batch.vel[b, n_p + j] - batch.vel[b, i], axis=-1)
        self._retired = batch.retired.copy()
        self._resolved = batch.resolved.copy()


def encounter_record(config: GuardiansConfig, policy: Any, trials: int, seed: int,
                     chunk: int = 100) -> dict[str, Any]:
    """Play ``trials`` episodes (seeds ``seed + t``, chunks as
    :func:`mozzie_eval.common.sweep.capture_probability` plays them) and set the environment's
    ``aligned`` record beside its recount by :class:`FirstEncounters`; the relative speeds at
    every guardian's own first close encounter and at the capturer's, against v0 (5.6)."""
    from mozzie_eval.common.sweep import Proportion, play_chunk

    v0 = config.v0
    own, capturer, captured, aligned, recount = [], [], [], [], []
    for index in range(-(-trials // chunk)):
        size = min(chunk, trials - index * chunk)
        seen = FirstEncounters(config, size)
        rec, _, _ = play_chunk(config, policy, seed, chunk, index, size, observe=seen)
        own.append(seen.speed[np.isfinite(seen.speed)])
        cap = rec["captured"]
        b, j = np.nonzero(cap)
        capturer.append(seen.speed[b, rec["capturer"][b, j], j])
        captured.append(cap.any(axis=1))
        aligned.append(rec["aligned"].any(axis=1))
        recount.append((seen.speed <= v0).any(axis=(1, 2)))
    own, capturer = np.concatenate(own), np.concatenate(capturer)
    captured, aligned, recount = (np.concatenate(x) for x in (captured, aligned, recount))

    def spread(x: np.ndarray) -> dict[str, Any]:
        if not x.size:
            return {"n": 0}
        q = np.percentile(x, [0, 10, 50, 90, 100])
        return {"n": int(x.size), "min": q[0], "p10": q[1], "median": q[2], "p90": q[3],
                "max": q[4], "within_v0": int((x <= v0).sum())}

    return {"v0": v0, "trials": int(trials), "p_cap": vars(Proportion.of(int(captured.sum()),
                                                                          trials)),
            "p_align": vars(Proportion.of(int(aligned.sum()), trials)),
            "recount_aligned": int(recount.sum()), "mismatches": int((recount != aligned).sum()),
            "own_first": spread(own), "capturer": spread(capturer)}


def p_align_cells() -> dict[str, tuple[GuardiansConfig, Any]]:
    """The cells of ``p-align-5.6``: velocity alignment on the guardians-gamma0.9 task (the
    benchmark report's cell) and at Fig. 5.11's boundary (Γ = 0.7, N_P = 10, K_r = 0, steady
    state), and random swarming at K_r = 0.9 (Γ = 0.9), whose fast swarm meets some intruders
    within v0: the control in which the record must book aligned encounters."""
    from mozzie_eval.benchmark.policies import task_policy
    from mozzie_eval.figures import guardians_sweep as gs

    task = TASKS["guardians-gamma0.9"]
    steady = {"warmup": fidelity_guardians.STEADY_WARMUP}
    return {
        "VelocityAlignment guardians-gamma0.9": (task.config, task_policy(
            "VelocityAlignment", "guardians", task)),
        "VelocityAlignment K_r=0 Γ=0.7 N_P=10": (gs.make_config("alignment", 0.7, 0.5, 10, steady),
                                                 gs.make_policy("alignment", 0.0)),
        "RandomSwarming K_r=0.9 Γ=0.9 N_P=10": (gs.make_config("random", 0.9, 0.5, 10, steady),
                                                gs.make_policy("random", 0.9)),
    }


def measure_p_align(ctx: Context) -> dict[str, Any]:
    """:func:`encounter_record` of every cell of :func:`p_align_cells`, ``budget.trials`` each."""
    out = {}
    for name, (config, policy) in p_align_cells().items():
        key = fid._key("encounter_record", config.to_dict(), fid._policy_id(policy),
                       ctx.budget.trials, ctx.seed, fid.code_version(FAMILY_CODE["guardians"]))
        out[name] = ctx.cache.get_or_run(key, lambda c=config, p=policy: encounter_record(
            c, p, ctx.budget.trials, ctx.seed))
    return out


def judge_p_align(data: dict[str, Any]) -> dict[str, Any]:
    """Held if the record equals its recount in every episode of every cell and some cell books
    aligned encounters (the record can book one): P_align = 0 is then the relative speeds', not
    the bookkeeping's."""
    reasons = [f"{n}: the record and its recount differ in {c['mismatches']} episodes"
               for n, c in data.items() if c["mismatches"]]
    if not any(c["p_align"]["successes"] for c in data.values()):
        reasons.append("no cell has an aligned encounter: the booking of one is not exercised")
    parts = []
    for name, c in data.items():
        own, cap = c["own_first"], c["capturer"]
        text = (f"{name}: P_cap {fid.fmt_prop(c['p_cap'])[0]}, P_align "
                f"{fid.fmt_prop(c['p_align'])[0]} (recount {c['recount_aligned']})")
        if own["n"]:
            text += (f"; ‖v_T/i‖ at a guardian's own first close encounter: median "
                     f"{own['median']:.2f}, 10–90 % {own['p10']:.2f}–{own['p90']:.2f}, min "
                     f"{own['min']:.2f} m/s ({own['within_v0']}/{own['n']} ≤ v0 = {c['v0']:.3f})")
        if cap["n"]:
            text += (f"; the capturer's: median {cap['median']:.2f}, min {cap['min']:.2f} "
                     f"({cap['within_v0']}/{cap['n']} ≤ v0)")
        parts.append(text)
    return fid.verdict("; ".join(parts), None, not reasons, "; ".join(reasons))


# ------------------------------------------------------------------ §3.5's alignment claim
#: Swarms per setting (``--quick``: the second).
MATING_SWARMS = {"default": 1000, "quick": 100}
#: Seconds each swarm flies (as ``mozzie-mating-success``).
MATING_HORIZON = 10.0
#: The project's parameters and the variants tried, as changes to :class:`MatingModelConfig`:
#: x_a = x_s removes the alignment state's shorter rest length (Table 3.1 allows x_a = x_s), and
#: ν_a = 0.6 widens alignment's range in velocity space (3.7).
MATING_VARIANTS: dict[str, dict[str, float]] = {
    "defaults (ν_a = 0.3, x_a = 0.3)": {},
    "x_a = x_s = 0.6": {"x_a": 0.6},
    "ν_a = 0.6": {"nu_a": 0.6},
}
#: Bootstrap resamples of the swarms behind the difference's interval.
MATING_BOOTSTRAP = 2000


def pursuit_outcomes(config: MatingModelConfig, swarms: int, horizon: float, seed: int
                     ) -> dict[str, np.ndarray]:
    """Fly ``swarms`` swarms for ``horizon`` s as :func:`mozzie_eval.figures.mating_success.run`
    does;
    per swarm the successful and the lost pursuits (dropped ones, whose female another male
    coupled with, count as neither), and per ended pursuit ‖v_f/i‖ at its start (the state at
    the start of the step that books it) and whether it succeeded."""
    model = MatingSwarm(config, swarms, seed)
    succeeded, lost = np.zeros(swarms), np.zeros(swarms)
    start_speed = np.full((swarms, config.n_males), np.nan)
    speeds, wins = [], []
    for _ in range(int(round(horizon / config.dt))):
        male_vel, female_vel = model.male_vel.copy(), model.female_vel.copy()
        events = model.step()
        b, i = np.nonzero(events["started"])
        female = model.target[b, i]
        start_speed[b, i] = np.linalg.norm(female_vel[b, female] - male_vel[b, i], axis=-1)
        for name, won in (("success", 1.0), ("ended", 0.0)):
            b, i = np.nonzero(events[name])
            speeds.append(start_speed[b, i])
            wins.append(np.full(b.size, won))
        succeeded += events["success"].sum(axis=1)
        lost += events["ended"].sum(axis=1)
    return {"succeeded": succeeded, "lost": lost, "start_speed": np.concatenate(speeds),
            "won": np.concatenate(wins)}


def ratio_difference(a: dict[str, np.ndarray], b: dict[str, np.ndarray], draws: int,
                     seed: int) -> dict[str, Any]:
    """Success per pursuit of ``a`` minus that of ``b``, the same swarms in both: the point
    estimate and a percentile bootstrap interval resampling the swarms jointly."""
    def ratio(s: np.ndarray, lost: np.ndarray) -> np.ndarray:
        with np.errstate(invalid="ignore", divide="ignore"):
            return s.sum(axis=-1) / (s.sum(axis=-1) + lost.sum(axis=-1))

    rng = np.random.default_rng(seed)
    picks = rng.integers(0, len(a["succeeded"]), (draws, len(a["succeeded"])))
    boot = (ratio(a["succeeded"][picks], a["lost"][picks])
            - ratio(b["succeeded"][picks], b["lost"][picks]))
    boot = boot[np.isfinite(boot)]
    low, high = np.percentile(boot, [2.5, 97.5]) if boot.size else (math.nan, math.nan)
    return {"estimate": float(ratio(a["succeeded"], a["lost"]) - ratio(b["succeeded"],
                                                                       b["lost"])),
            "ci": [float(low), float(high)]}


def mating_summary(out: dict[str, np.ndarray], config: MatingModelConfig, seed: int
                   ) -> dict[str, Any]:
    """Success per pursuit (bootstrap interval over swarms), the pursuits that ended, and the
    start speeds: median, and the share within (3.15)'s √(c_p(ρ_s² − ρ_p²))."""
    from mozzie_eval.figures.mating_success import ratio_interval

    speed, won = out["start_speed"], out["won"]
    bound = math.sqrt(config.c_p * (config.rho_s**2 - config.rho_p**2))
    median = float(np.median(speed)) if speed.size else math.nan
    return {"success_per_pursuit": ratio_interval(out["succeeded"], out["succeeded"]
                                                  + out["lost"], seed),
            "pursuits": int(won.size), "median_start_speed": median,
            "bound_3_15": bound, "within_3_15": int((speed < bound).sum()),
            "success_above_median": _share(won, speed > median),
            "success_below_median": _share(won, speed <= median)}


def _share(won: np.ndarray, where: np.ndarray) -> float:
    """The share of ``won`` where ``where`` holds (NaN over no pursuits)."""
    return float(won[where].mean()) if where.any() else math.nan


def measure_mating(ctx: Context) -> dict[str, Any]:
    """Every variant of :data:`MATING_VARIANTS` with its alignment (ν_a) and without (ν_a = 0),
    on the same swarms (seeds ``seed + b``)."""
    swarms = MATING_SWARMS["quick" if ctx.budget.name == "quick" else "default"]
    out = {}
    for name, changes in MATING_VARIANTS.items():
        on = MatingModelConfig(**changes)
        runs = {}
        for label, cfg in (("with", on), ("without", dataclasses.replace(on, nu_a=0.0))):
            key = fid._key("pursuit_outcomes", dataclasses.asdict(cfg), swarms, MATING_HORIZON,
                           ctx.seed, fid.code_version(FAMILY_CODE["mating"]))
            runs[label] = {k: np.asarray(v) for k, v in ctx.cache.get_or_run(
                key, lambda c=cfg: pursuit_outcomes(c, swarms, MATING_HORIZON,
                                                    ctx.seed)).items()}
        out[name] = {"changes": changes, "nu_a": on.nu_a,
                     **{label: mating_summary(r, on, ctx.seed) for label, r in runs.items()},
                     "difference": ratio_difference(runs["with"], runs["without"],
                                                    MATING_BOOTSTRAP, ctx.seed)}
    return {"swarms": swarms, "horizon": MATING_HORIZON, "variants": out}


def _mating_line(name: str, v: dict[str, Any]) -> str:
    w, wo, d = v["with"], v["without"], v["difference"]
    return (f"{name}: {w['success_per_pursuit']['estimate']:.3f} with alignment against "
            f"{wo['success_per_pursuit']['estimate']:.3f} without (Δ {d['estimate']:+.3f} "
            f"[{d['ci'][0]:+.3f}, {d['ci'][1]:+.3f}]; {w['pursuits']} / {wo['pursuits']} pursuits; "
            f"median ‖v_f/i‖ at the start {w['median_start_speed']:.2f} / "
            f"{wo['median_start_speed']:.2f} m/s)")


def _ci(summary: dict[str, Any]) -> str:
    low, high = summary["success_per_pursuit"]["ci"]
    return f"[{low:.3f}, {high:.3f}]"


def judge_mating(data: dict[str, Any]) -> dict[str, Any]:
    """Held if, at the project's parameters (the first variant), alignment raises success per
    pursuit beyond the interval of the paired difference; the reason names the variants under
    which it does."""
    variants = data["variants"]
    names = list(variants)
    rises = {n: variants[n]["difference"]["ci"][0] > 0 for n in names}
    measured = (f"{data['swarms']} swarms × {data['horizon']:g} s: "
                + "; ".join(_mating_line(n, v) for n, v in variants.items()))
    intervals = "; ".join(f"{n}: with {_ci(v['with'])}, without {_ci(v['without'])}"
                          for n, v in variants.items())
    default = variants[names[0]]
    others = [n for n in names[1:] if rises[n]]
    reason = (f"at the project's parameters ({names[0]}) alignment does not raise success per "
              f"pursuit (Δ {default['difference']['estimate']:+.3f} "
              f"[{default['difference']['ci'][0]:+.3f}, {default['difference']['ci'][1]:+.3f}]); "
              + (f"it does with {', '.join(others)}" if others
                 else "nor with any variant tried"))
    return fid.verdict(measured, intervals, rises[names[0]], reason)


def claims(code: Sequence[str]) -> tuple[Any, ...]:
    """The three claims, as :class:`mozzie_eval.figures.fidelity_core.Claim` rows (``code``: the
    report's guardian modules, which the guardian rows depend on too)."""
    own = ("mozzie_eval.figures.fidelity_checks",)
    return (
        fid.Claim("tasks-dt", "§5.3.2 (5.18), docs/model.md (dt)",
                  "Every benchmark task's metric is converged in dt: its best tuned scripted "
                  "baseline scores the same at the task's dt and at dt/2 on the same episodes "
                  "(within 0.02 for P_cap / p_couple, 2 % of the range for returns and J_G, "
                  "2 % for J), and so does random swarming K_r = 0.3 at Γ = 0.7",
                  measure_tasks_dt, judge_tasks_dt,
                  tuple(sorted({m for c in FAMILY_CODE.values() for m in c})) + own
                  + ("mozzie_envs.tasks",)),
        fid.Claim("p-align-5.6", "§5.3.1, (5.6)",
                  "P_align: an intruder's first close encounter with some guardian comes with "
                  "‖v_T/i‖ ≤ v0 (5.6), the ball of Prop. 5.2; the record counts it correctly, "
                  "so velocity alignment's P_align = 0 with P_cap = 1 is the relative speeds'",
                  measure_p_align, judge_p_align, tuple(code) + own
                  + ("mozzie_eval.figures.guardians_sweep",)),
        fid.Claim("sec3.5-alignment", "§3.5, Prop. 3.1 (3.12), Prop. 3.2 (3.15)",
                  "The males' velocity alignment raises the chance that a pursuit succeeds "
                  "(Definition 3.1): success per pursuit with alignment above that without",
                  measure_mating, judge_mating, FAMILY_CODE["mating"] + own
                  + ("mozzie_eval.figures.mating_success",)),
    )
