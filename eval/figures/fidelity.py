"""The fidelity report: every quantitative claim of Chapters 4–6, re-measured with the project.

Usage::

    mozzie-fidelity [--out results] [--quick] [--only CLAIM ...] [--trials N] [--workers N]
        [--seed 0] [--list]
    python -m mozzie_eval.figures.fidelity ...

Each claim of :data:`CLAIMS` pairs the dissertation's statement (with its section, figure or
equation) with a measurement made by the project's own tools — the closed forms of
:mod:`mozzie_envs.analysis`, :func:`mozzie_eval.common.sweep.capture_probability` on the
configurations of :mod:`mozzie_eval.figures.guardians_sweep` and
:mod:`mozzie_eval.figures.capture_regions`, the
rollouts of :mod:`mozzie_eval.figures.pursuit_table`, the speed runs of
:mod:`mozzie_eval.figures.swarm_speed` and
the cells of :mod:`mozzie_eval.figures.payoff_matrix` — and judges it "held" or "not held", with the
reason where not. Every environment is the environment's default configuration apart from what
the claim sets (Γ, α, N_P, the strategy), so the report follows the project's protocol; the one
thing a claim sets beyond those is the steady state of Figs. 5.9 and 5.11 (docs/model.md): their
cells use the warm-up :data:`STEADY_WARMUP` instead of the environment's 10 s. Where the text's
sentence and its own table or figure disagree, the claim follows what the table prints and says
so (Table 4.2).

Statistics: proportions carry 95 % Wilson intervals; means over episodes carry mean ± 1.96·s/√n.
A claimed exact proportion ("never", "always") is held only if every trial agrees; a claimed
"≈ p" is held if the interval comes within :data:`APPROX_TOL` of p; an ordering is judged on the
point estimates (the intervals are shown beside them), except the motion of Fig. 5.9's optimum,
which must also be resolved by a parametric bootstrap (:func:`judge_optimum_moves`).

Budgets (trials per P_cap cell; Chapter 4 control period; speed runs; game episodes) are in
:data:`BUDGETS`: the default gives intervals of about ±0.06 at P_cap = 0.5, ``--quick`` is a fast
check of the machinery whose verdicts are not to be trusted. ``--trials`` overrides the trials
of every P_cap cell and of the game.

Resumable: every simulation (a P_cap cell, a pursuit rollout, a speed run, a game cell) and every
claim's measurement is cached in ``<out>/fidelity/cache.json`` under a key of everything it
depends on (configuration, policy, trials, seed, budget and a hash of the source of the modules
involved), rewritten atomically after each entry; a rerun reuses what did not change and an
interrupted one continues where it stopped. The verdicts are recomputed from the measurements at
every run. Writes ``fidelity.json`` and ``fidelity.md`` atomically under ``<out>/fidelity/``.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import importlib.util
import inspect
import json
import math
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import mozzie_envs
from mozzie_envs import analysis
from mozzie_envs.guardians.config import GuardiansConfig
from mozzie_eval.benchmark.report import Cache
from mozzie_eval.common.io import remove_stale_temps, write_json_atomic, write_text_atomic
from mozzie_eval.figures import fidelity_checks

#: Tolerance of an "≈ p" proportion claim: held if the Wilson interval reaches within it of p.
APPROX_TOL = 0.02


# ------------------------------------------------------------------------------------ budgets
@dataclass(frozen=True)
class Budget:
    """How much simulation each claim gets."""

    name: str
    trials: int  # per P_cap cell (Chapter 5)
    map_trials: int  # per point of the capture-region map (short episodes)
    pursuit_dt: float  # control period of the deterministic Chapter 4 runs (s)
    pursuit_seeds: int  # episodes of the noisy Table 4.2 condition
    kr: tuple[float, ...]  # K_r grid of Fig. 5.9
    speed_envs: int  # environments per (K_r, W) of Fig. 5.7
    speed_settle: float
    speed_measure: float
    speed_w: tuple[float, ...]  # W grid of Fig. 5.7 (rad/√s)
    game_episodes: int  # per cell of the §6.2.3 game
    bisect_dt: float  # step of the Γ′ bisection (s)


#: Fig. 5.9's K_r grid: 0 to 0.9 in steps of 0.1 ((5.17): K_r ∈ [0, 1)). The optimum moves by
#: less than 0.1 between N_P = 6 and 14 (README), so a coarser grid cannot place it.
FIG_5_9_KR = tuple(round(0.1 * i, 1) for i in range(10))

BUDGETS = {
    "default": Budget("default", trials=200, map_trials=100, pursuit_dt=2e-4, pursuit_seeds=20,
                      kr=FIG_5_9_KR, speed_envs=8, speed_settle=10.0,
                      speed_measure=20.0,
                      speed_w=tuple(float(w) for w in np.geomspace(0.1, 20.0, 10)),
                      game_episodes=200, bisect_dt=0.002),
    "quick": Budget("quick", trials=40, map_trials=20, pursuit_dt=1e-3, pursuit_seeds=5,
                    kr=(0.0, 0.3, 0.9), speed_envs=2, speed_settle=4.0, speed_measure=6.0,
                    speed_w=(0.2, 1.0, 5.0), game_episodes=20, bisect_dt=0.01),
}


# -------------------------------------------------------------------------- code versions
#: Module groups whose source a result depends on (packages: every .py file under them).
PURSUIT_CODE = ("mozzie_envs.core", "mozzie_envs.pursuit", "mozzie_baselines.pursuit",
                "mozzie_eval.common.rollout", "mozzie_eval.figures.pursuit_table")
GUARDIANS_CODE = ("mozzie_envs.core", "mozzie_envs.guardians", "mozzie_envs.analysis",
                  "mozzie_baselines.guardians", "mozzie_eval.common.sweep")


def code_version(modules: Sequence[str]) -> str:
    """SHA-256 prefix of the source of ``modules`` (a package: all its ``.py`` files)."""
    digest = hashlib.sha256()
    for name in sorted(set(modules)):
        origin = Path(importlib.util.find_spec(name).origin)
        files = sorted(origin.parent.rglob("*.py")) if origin.name == "__init__.py" else [origin]
        for path in files:
            digest.update(str(path.relative_to(origin.parent)).encode())
            digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _key(*parts: Any) -> str:
    return json.dumps(parts, sort_keys=True, default=str, separators=(",", ":"))


def _policy_id(policy: Any) -> dict[str, Any]:
    """A policy's class and its plain parameters (its defaults are in the code version)."""
    plain = {k: v for k, v in vars(policy).items()
             if isinstance(v, (bool, int, float, str, type(None)))}
    return {"class": type(policy).__name__, "params": plain}


# ----------------------------------------------------------------------------- simulations
@dataclass
class Context:
    """What a claim's measurement gets: the budget, the seed, the workers and the cache."""

    budget: Budget
    seed: int
    workers: int
    cache: Cache

    def p_cap(self, config: GuardiansConfig, policy: Any, trials: int | None = None
              ) -> dict[str, Any]:
        """Cached :func:`mozzie_eval.common.sweep.capture_probability` of one cell, with the counts
        the
        claims need (capture among encounters, among aligned encounters)."""
        from mozzie_eval.common.sweep import Proportion, capture_probability

        trials = trials or self.budget.trials
        chunk = min(trials, 100)
        key = _key("p_cap", config.to_dict(), _policy_id(policy), trials, self.seed, chunk,
                   code_version(GUARDIANS_CODE))

        def compute() -> dict[str, Any]:
            res = capture_probability(config, policy, trials, seed=self.seed,
                                      workers=self.workers, chunk=chunk)
            out = res.outcomes
            cap, enc, ali = (out[k].astype(bool) for k in ("captured", "encounter", "aligned"))
            return {"p_cap": vars(res.p_cap), "p_enctr": vars(res.p_enctr),
                    "p_align": vars(res.p_align),
                    "cap_given_enctr": vars(Proportion.of(int((cap & enc).sum()), int(enc.sum()))),
                    "cap_given_aligned": vars(Proportion.of(int((cap & ali).sum()),
                                                            int(ali.sum()))),
                    "seconds": res.seconds}

        return self.cache.get_or_run(key, compute)

    def pursuit(self, condition: str, law: str, dt: float | None = None) -> dict[str, Any]:
        """Cached Fig. 4.6 rollout of one law under one condition of
        :func:`mozzie_eval.figures.pursuit_table.condition_configs` (control period ``dt`` of the
        deterministic ones, default the budget's): each metric's mean and interval."""
        from mozzie_eval.common.rollout import rollout
        from mozzie_eval.figures import pursuit_table as pt
        from mozzie_eval.figures.payoff_matrix import mean_interval

        config = pt.condition_configs(dt or self.budget.pursuit_dt)[condition]
        seeds = self.budget.pursuit_seeds
        key = _key("pursuit", condition, law, dataclasses.asdict(config), seeds, self.seed,
                   code_version(PURSUIT_CODE))

        def compute() -> dict[str, Any]:
            res = rollout(config, pt.make_law(pursuit_law_specs()[law], config),
                          num_envs=pt.num_envs_for(config, seeds), seed=self.seed)
            captured = res.metrics["captured"].astype(bool)
            return {name: mean_interval(values[captured] if name == "T_cap" else values)
                    for name, values in res.metrics.items()}

        return self.cache.get_or_run(key, compute)


# ------------------------------------------------------------------------------- verdicts
def fmt_prop(p: dict[str, Any]) -> tuple[str, str]:
    """(``k/n = p``, ``[low, high]``) of a proportion."""
    est = "—" if p["trials"] == 0 else f"{p['estimate']:.3f}"
    return f"{p['successes']}/{p['trials']} = {est}", f"[{p['ci'][0]:.3f}, {p['ci'][1]:.3f}]"


def exact_proportion(props: dict[str, dict[str, Any]], value: float) -> tuple[bool, str]:
    """Held if every proportion is exactly ``value`` (0 or 1: "never" / "always") in all trials;
    the reason names the cells that break it. Cells without trials do not count."""
    bad = [name for name, p in props.items()
           if p["trials"] and p["successes"] != round(value * p["trials"])]
    empty = [name for name, p in props.items() if not p["trials"]]
    if bad:
        return False, "; ".join(f"{n}: {fmt_prop(props[n])[0]}" for n in bad)
    if len(empty) == len(props):
        return False, "no trials to judge"
    return True, ""


def approx_proportion(props: dict[str, dict[str, Any]], value: float,
                      tol: float = APPROX_TOL) -> tuple[bool, str]:
    """Held if each proportion's 95 % interval reaches within ``tol`` of ``value`` ("≈ p")."""
    bad = [name for name, p in props.items()
           if p["ci"][0] > value + tol or p["ci"][1] < value - tol]
    if bad:
        return False, "; ".join(f"{n}: {' '.join(fmt_prop(props[n]))}" for n in bad)
    return True, ""


def smallest(values: dict[str, float], best: str, largest: bool = False) -> tuple[bool, str]:
    """Held if ``values[best]`` is strictly below (``largest``: above) every other value; the
    reason names those that beat or tie it."""
    sign = -1.0 if largest else 1.0
    beaten = [n for n, v in values.items() if n != best and sign * v <= sign * values[best]]
    if beaten:
        word = "largest" if largest else "smallest"
        return False, (f"{best} {values[best]:.3g} is not the {word}: "
                       + ", ".join(f"{n} {values[n]:.3g}" for n in beaten))
    return True, ""


def non_decreasing(labels: Sequence[str], values: Sequence[float], strict_end: bool = True
                   ) -> tuple[bool, str]:
    """Held if ``values`` never decrease along ``labels`` and (``strict_end``) end above where
    they start."""
    drops = [f"{labels[k]} → {labels[k + 1]}: {values[k]:g} → {values[k + 1]:g}"
             for k in range(len(values) - 1) if values[k + 1] < values[k]]
    if drops:
        return False, "decreases " + "; ".join(drops)
    if strict_end and len(values) > 1 and not values[-1] > values[0]:
        return False, f"does not move: {values[0]:g} at {labels[0]} and {labels[-1]}"
    return True, ""


# ------------------------------------------------------------------------------ the claims
@dataclass(frozen=True)
class Claim:
    """A quantitative claim: ``measure(ctx) -> data`` (cached), ``judge(data) -> row fields``."""

    id: str
    source: str
    statement: str
    measure: Callable[[Context], dict[str, Any]]
    judge: Callable[[dict[str, Any]], dict[str, Any]]
    code: tuple[str, ...]


def verdict(measured: str, interval: str | None, held: bool, reason: str = "") -> dict[str, Any]:
    """The judged fields of a row."""
    return {"measured": measured, "interval": interval, "held": bool(held),
            "reason": "" if held else reason}


# Chapter 4 --------------------------------------------------------------------------------
TEXT_LAWS = ("BioInspired", "PartialStability", "SlidingMode")  # u_A, u_B, u_C
NAIVE_LAWS = ("Naive1", "Naive2")  # u_D with μ* = 0.4, 0.7: the naive laws of Figs. 4.6-4.7
CHAPTER_4_LAWS = TEXT_LAWS + NAIVE_LAWS
#: Table 4.2's naive law. The text does not state its μ*, but u_D's radial command is the
#: constant μ* whatever the (noisy) measurements, so the table's commanded μ_max = 0.80 is μ*.
TABLE_NAIVE = "Naive0.8"
TABLE_NAIVE_MU = 0.8
TABLE_4_2_LAWS = TEXT_LAWS + (TABLE_NAIVE,)
_NAIVE_MU = {"Naive1": 0.4, "Naive2": 0.7, TABLE_NAIVE: TABLE_NAIVE_MU}  # μ* of each u_D row


def pursuit_law_specs() -> dict[str, tuple[type, dict[str, Any]]]:
    """The pursuit table's laws (:func:`mozzie_eval.figures.pursuit_table.law_specs`) and Table
    4.2's
    naive law (μ* = :data:`TABLE_NAIVE_MU`)."""
    from mozzie_baselines.pursuit import Naive
    from mozzie_eval.figures import pursuit_table as pt

    return {**pt.law_specs(), TABLE_NAIVE: (Naive, {"mu_star": TABLE_NAIVE_MU})}


def _pursuit_metrics(condition: str, metrics: Sequence[str],
                     laws: Sequence[str] = CHAPTER_4_LAWS,
                     dt: float | None = None) -> Callable[[Context], dict]:
    def measure(ctx: Context) -> dict[str, Any]:
        runs = {law: ctx.pursuit(condition, law, dt) for law in laws}
        return {"condition": condition, "dt": dt or ctx.budget.pursuit_dt,
                "metrics": {m: {law: runs[law][m] for law in laws} for m in metrics}}
    return measure


def initial_radial_command() -> float:
    """u_A's radial command μ_A at t = 0 of the Fig. 4.6 scenario (ideal): x3²/x1 + N'_r
    sat(x2/|v_cl| + 1) of (4.24) into (4.8), from the environment's first observation."""
    from mozzie_baselines.pursuit import BioInspired
    from mozzie_envs.pursuit.batch import PURSUER, PursuitBatch
    from mozzie_eval.figures import pursuit_table as pt

    obs = PursuitBatch(pt.base_config(), 1).reset(seed=0)[:, PURSUER]
    return float(BioInspired().acceleration(obs)[0, 0])


def measure_fig_4_6_naive(ctx: Context) -> dict[str, Any]:
    """Fig. 4.6's radial figures of all five laws, with T_cap and u_A's command at t = 0."""
    data = _pursuit_metrics("ideal", ("mu_max", "E_mu", "T_cap"))(ctx)
    return {**data, "mu_A_0": initial_radial_command()}


def judge_fig_4_6_naive(data: dict[str, Any]) -> dict[str, Any]:
    """The ordering of u_A against all five laws; where a naive law beats it, say why: its
    radial command is the constant μ* (μ_max = μ*, E_μ = μ*²·T_cap)."""
    row = _ordering_judge(("mu_max", "E_mu"), CHAPTER_4_LAWS)(data)
    if row["held"]:
        return row
    t = _means(data, "T_cap", CHAPTER_4_LAWS)
    notes = [f"{n} commands the constant μ* = {_NAIVE_MU[n]:g} (μ_max = μ*, E_μ = μ*²·T_cap = "
             f"{_NAIVE_MU[n] ** 2:g} × {t[n]:.3g} s) while u_A commands "
             f"{data['mu_A_0']:.3g} at t = 0 ((4.24): x3²/x1 + N'_r sat(x2/|v_cl| + 1)) and "
             f"captures sooner, at {t['BioInspired']:.3g} s; μ* < ū_T = 0.5, no robustness "
             f"is claimed for it (dt = {data['dt'] * 1e3:g} ms)"
             for n in NAIVE_LAWS if n in row["reason"]]
    return {**row, "reason": row["reason"] + " — " + "; ".join(notes)}


def judge_fig_4_7_etot(data: dict[str, Any]) -> dict[str, Any]:
    """u_A's E_tot against the five laws after the near miss; where a naive law spends less,
    split its E_tot into the constant radial μ*²·T and the normal part, beside its J."""
    row = _ordering_judge(("E_tot",), CHAPTER_4_LAWS)(data)
    if row["held"]:
        return row
    e_mu, e_tot, j = (_means(data, m, CHAPTER_4_LAWS) for m in ("E_mu", "E_tot", "J"))
    a = "BioInspired"
    notes = [f"{n}'s radial command is the constant μ* = {_NAIVE_MU[n]:g}: E_μ {e_mu[n]:.3f} "
             f"(μ*² × {data['horizon']:g} s) against u_A's {e_mu[a]:.3f}, normal "
             f"{e_tot[n] - e_mu[n]:.3f} against {e_tot[a] - e_mu[a]:.3f}; it tracks worse "
             f"(J {j[n]:.3g} against {j[a]:.3g}); μ* < ū_T = 0.5 (dt = {data['dt'] * 1e3:g} ms)"
             for n in NAIVE_LAWS if n in row["reason"]]
    return {**row, "reason": row["reason"] + " — " + "; ".join(notes)}


def measure_fig_4_7_etot(ctx: Context) -> dict[str, Any]:
    from mozzie_eval.figures import pursuit_table as pt

    data = _pursuit_metrics("near_miss", ("E_tot", "E_mu", "J"))(ctx)
    return {**data, "horizon": pt.NEAR_MISS_CHANGES["max_time"]}


def _means(data: dict[str, Any], metric: str, laws: Sequence[str]) -> dict[str, float]:
    return {law: data["metrics"][metric][law]["mean"] for law in laws}


def _ordering_judge(metrics: Sequence[str], laws: Sequence[str], best: str = "BioInspired",
                    largest: bool = False) -> Callable[[dict], dict]:
    def judge(data: dict[str, Any]) -> dict[str, Any]:
        held, reasons = True, []
        for m in metrics:
            ok, why = smallest(_means(data, m, laws), best, largest)
            held &= ok
            if not ok:
                reasons.append(f"{m}: {why}")
        measured = "; ".join(f"{m}: " + ", ".join(f"{law} {v:.3g}" for law, v in
                                                  _means(data, m, laws).items())
                             for m in metrics)
        ci = [data["metrics"][m][best]["ci"] for m in metrics]
        interval = None if any(c[0] is None or not math.isfinite(c[0]) for c in ci) else (
            "; ".join(f"{best} {m} [{c[0]:.3g}, {c[1]:.3g}]" for m, c in zip(metrics, ci,
                                                                            strict=True)))
        return verdict(measured, interval, held, "; ".join(reasons))
    return judge


TABLE_4_2_METRICS = ("mu_max", "U_max", "E_mu", "E_tot", "T_cap")


def measure_table_4_2(ctx: Context) -> dict[str, Any]:
    """Table 4.2's laws (its naive law μ* = 0.8) under the motor limit and the hovercraft's
    noise, and, as the control, under the motor limit alone at the noisy condition's 10 ms."""
    from mozzie_eval.figures import pursuit_table as pt

    noisy = _pursuit_metrics("saturated+noise", TABLE_4_2_METRICS, TABLE_4_2_LAWS)(ctx)
    return {**noisy, "without_noise": _pursuit_metrics("saturated", TABLE_4_2_METRICS,
                                                       TABLE_4_2_LAWS, pt.NOISE_DT)(ctx)}


#: Table 4.2's u_A row as the table prints it: (metric, laws compared, largest wins). There u_A's
#: μ_max 0.81 is not below the naive 0.80, so "the smallest acceleration" is μ_max against u_B,
#: u_C and U_max against all four.
TABLE_4_2_UA = (("mu_max", TEXT_LAWS, False), ("U_max", TABLE_4_2_LAWS, False),
                ("E_mu", TABLE_4_2_LAWS, False), ("E_tot", TABLE_4_2_LAWS, False),
                ("T_cap", TABLE_4_2_LAWS, True))


def _table_4_2_ua_verdict(data: dict[str, Any]) -> dict[str, Any]:
    rows = [_ordering_judge((m, ), laws, largest=largest)(data)
            for m, laws, largest in TABLE_4_2_UA]
    row = rows[0]
    for other in rows[1:]:
        row = _merge(row, other)
    return row


def judge_table_4_2_ua(data: dict[str, Any]) -> dict[str, Any]:
    """u_A against Table 4.2's laws with noise; where it fails, the same columns without the
    noise (the same laws and limit, deterministic), to tell the noise model's part."""
    row = _table_4_2_ua_verdict(data)
    if row["held"]:
        return row
    a, quiet = "BioInspired", data["without_noise"]
    control = _table_4_2_ua_verdict(quiet)
    failed = []
    for m, laws, largest in TABLE_4_2_UA:
        ok, _ = smallest(_means(data, m, laws), a, largest)
        if not ok:
            noisy, calm = _means(data, m, laws), _means(quiet, m, laws)
            beaten = [n for n in laws if n != a and (noisy[n] >= noisy[a] if largest
                                                     else noisy[n] <= noisy[a])]
            failed.append(f"{m} u_A {calm[a]:.3g} → {noisy[a]:.3g}, " + ", ".join(
                f"{n} {calm[n]:.3g} → {noisy[n]:.3g}" for n in beaten))
    head = ("without the noise (motor limit only, same 10 ms) u_A holds every column"
            if control["held"]
            else "without the noise it fails too (" + control["reason"] + ")")
    return {**row, "reason": row["reason"] + f" — {head}; without → with noise: "
            + "; ".join(failed) + ". The simulated errors are Table 4.1's, white at every "
            "10 ms sample, where the hovercraft filtered its measurements: the maxima are "
            "single-sample spikes"}


def judge_table_4_2_naive(data: dict[str, Any]) -> dict[str, Any]:
    """Table 4.2's naive row: the shortest T_cap and the largest energy expenditure. In the
    printed table that is E_μ (0.79, the largest), not E_tot (2.38 < partial stability's 2.48),
    so E_μ is judged and E_tot shown."""
    fast, why_t = smallest(_means(data, "T_cap", TABLE_4_2_LAWS), TABLE_NAIVE)
    costly, why_e = smallest(_means(data, "E_mu", TABLE_4_2_LAWS), TABLE_NAIVE, largest=True)
    measured = "; ".join(f"{m}: " + ", ".join(f"{law} {v:.3g}" for law, v in
                                              _means(data, m, TABLE_4_2_LAWS).items())
                         for m in ("T_cap", "E_mu", "E_tot"))
    return verdict(measured, None, fast and costly, "; ".join(w for w in (why_t, why_e) if w))


# Chapter 5: capture conditions ------------------------------------------------------------
#: The (α, Γ) points of the capture-region claims; Table 5.2's α = 0.5 and the map's α = 0.3.
R1_POINTS = ((0.5, 0.5), (0.5, 0.9), (0.3, 0.9))  # Γ < 1: Prop. 5.1
R3_POINTS = ((0.5, 4.4), (0.3, 3.2))  # Γ > 2/(1 − α): Cor. 5.1
R2_POINTS = ((0.5, 2.0), (0.5, 3.0), (0.3, 2.0))  # (5.8) holds: Cor. 5.2
STATIC_NP = 10
MAX_CIRCLING_NP = 40


def _map_cell(ctx: Context, policy: str, alpha: float, gamma: float) -> dict[str, Any]:
    """A point of :mod:`mozzie_eval.figures.capture_regions` (its short-episode protocol)."""
    from mozzie_eval.figures import capture_regions as cr

    point = next(p for p in cr.simulation_points([alpha], [gamma], STATIC_NP, MAX_CIRCLING_NP)
                 if p["policy"] == policy)
    if not point["simulated"]:
        return {"required_np": point["required_np"], "simulated": False}
    config, pol = cr.point_setup(point, cr.ENV)
    return {**ctx.p_cap(config, pol, ctx.budget.map_trials), "n_guardians": point["n_guardians"],
            "required_np": point["required_np"], "simulated": True}


def _label(alpha: float, gamma: float) -> str:
    return f"α={alpha:g} Γ={gamma:g}"


def measure_prop_5_1(ctx: Context) -> dict[str, Any]:
    """Static ring at Γ < 1."""
    return {_label(a, g): {**_map_cell(ctx, "Static", a, g),
                           "closed_form": bool(analysis.static_never_captures(
                               2.7, *_never_args(a, g)))} for a, g in R1_POINTS}


def _never_args(alpha: float, gamma: float) -> tuple[float, float, float]:
    """(v_T, ρ_s, ρ_p) of (Γ, α) with Table 5.1's guardians, for Prop. 5.1's (5.1)."""
    v_t, rho_p = analysis.speed_from_nondimensional(gamma, alpha)
    return float(v_t), 1.0, float(rho_p)


def judge_prop_5_1(data: dict[str, Any]) -> dict[str, Any]:
    props = {k: v["p_cap"] for k, v in data.items()}
    held, why = exact_proportion(props, 0.0)
    if not all(v["closed_form"] for v in data.values()):
        held, why = False, "(5.1) does not hold at every point: " + why
    return verdict(_joined(props), _intervals(props), held, why)


def measure_cor_5_1(ctx: Context) -> dict[str, Any]:
    return {_label(a, g): {**_map_cell(ctx, "Static", a, g),
                           "closed_form": bool(analysis.static_guaranteed(g, a))}
            for a, g in R3_POINTS}


def judge_cor_5_1(data: dict[str, Any]) -> dict[str, Any]:
    props = {k: v["cap_given_enctr"] for k, v in data.items()}
    held, why = exact_proportion(props, 1.0)
    if not all(v["closed_form"] for v in data.values()):
        held, why = False, "(5.7) does not hold at every point"
    return verdict(_joined(props), _intervals(props), held, why)


def measure_cor_5_2(ctx: Context) -> dict[str, Any]:
    return {_label(a, g): {**_map_cell(ctx, "Circling", a, g),
                           "closed_form": bool(analysis.circling_guaranteed(g, a))}
            for a, g in R2_POINTS}


def judge_cor_5_2(data: dict[str, Any]) -> dict[str, Any]:
    sim = {k: v for k, v in data.items() if v["simulated"]}
    props = {f"{k} N_P={v['n_guardians']}": v["p_cap"] for k, v in sim.items()}
    held, why = exact_proportion(props, 1.0)
    if not all(v["closed_form"] for v in data.values()) or len(sim) < len(data):
        held, why = False, "(5.8) or the A.2 count fails at a point meant to satisfy it"
    return verdict(_joined(props), _intervals(props), held, why)


def measure_fig_5_3(ctx: Context) -> dict[str, Any]:
    from mozzie_eval.figures import capture_regions as cr

    alpha = np.linspace(0.02, 0.98, 49)
    gamma = np.linspace(0.2, 10.0, 99)
    regions = cr.region_map(alpha, gamma)
    bounds = cr.boundaries(alpha)
    return {"R1_meets_R2": bool((regions["R1"] & (regions["R2"] | regions["R3"])).any()),
            "d2_min": float(bounds["d2"].min()),
            "d2_below_d3": bool((bounds["d2"] < bounds["d3"]).all()),
            "prop_5_1": measure_prop_5_1(ctx), "cor_5_1": measure_cor_5_1(ctx),
            "cor_5_2": measure_cor_5_2(ctx)}


def judge_fig_5_3(data: dict[str, Any]) -> dict[str, Any]:
    parts = {"R1 static never": judge_prop_5_1(data["prop_5_1"]),
             "R3 static always": judge_cor_5_1(data["cor_5_1"]),
             "R2 circling always": judge_cor_5_2(data["cor_5_2"])}
    reasons = [f"{k}: {v['reason']}" for k, v in parts.items() if not v["held"]]
    if data["R1_meets_R2"] or not data["d2_below_d3"] or data["d2_min"] <= 1.0:
        reasons.append("closed-form regions not ordered 1 < ∂2 < ∂3")
    measured = (f"∂2 ≥ {data['d2_min']:.3f} > 1, ∂2 < ∂3: {data['d2_below_d3']}; "
                f"simulated points agreeing: "
                f"{sum(v['held'] for v in parts.values())}/{len(parts)} groups")
    return verdict(measured, None, not reasons, "; ".join(reasons))


# Chapter 5: v0 and Γ′ ---------------------------------------------------------------------
def measure_v0(ctx: Context) -> dict[str, Any]:
    """(5.6) against the configuration's v0, and capture among the aligned encounters of the
    static (R3), circling (R2) and random-swarming (Γ = 0.9, K_r = 0.3) cells."""
    from mozzie_eval.figures import guardians_sweep as gs

    config = gs.make_config("random", 0.9, 0.5, 10, {})
    cells = {**{f"Static {_label(a, g)}": _map_cell(ctx, "Static", a, g) for a, g in R3_POINTS},
             **{f"Circling {_label(a, g)}": _map_cell(ctx, "Circling", a, g)
                for a, g in R2_POINTS},
             "RandomSwarming K_r=0.3 Γ=0.9": ctx.p_cap(config, gs.make_policy("random", 0.3))}
    aligned = {k: v["cap_given_aligned"] for k, v in cells.items() if "cap_given_aligned" in v}
    return {"config_v0": config.v0, "formula": float(analysis.v0(config.gamma, config.alpha,
                                                                 config.intruder_speed)),
            "certified": float(analysis.certified_relative_speed(
                config.certificate_gain, config.rho_s, config.rho_p)),
            "aligned": aligned}


def judge_v0(data: dict[str, Any]) -> dict[str, Any]:
    from mozzie_eval.common.sweep import Proportion

    aligned = data["aligned"]
    pooled = vars(Proportion.of(sum(p["successes"] for p in aligned.values()),
                                sum(p["trials"] for p in aligned.values())))
    held, why = exact_proportion(aligned, 1.0)
    if not math.isclose(data["config_v0"], data["formula"], rel_tol=1e-9):
        held, why = False, f"config v0 {data['config_v0']:.4g} ≠ (5.6) {data['formula']:.4g}"
    text, ci = fmt_prop(pooled)
    return verdict(f"v0 = {data['config_v0']:.3f} m/s at Table 5.2 (certified by c: "
                   f"{data['certified']:.3f}); P(capture | ‖v_T/P‖ ≤ v0) = {text} over "
                   f"{len(aligned)} cells", ci, held, why)


#: §5.4.3's testbed: ū_P = 6, ρ_s = 0.6, ρ_p = 0.4, τ = 0.17 s; a static guardian met head-on.
TESTBED = {"accel_limit": 6.0, "rho_s": 0.6, "rho_p": 0.4, "latency": 0.17}


def testbed_config(intruder_speed: float, dt: float, latency: float | None = None
                   ) -> GuardiansConfig:
    """One static guardian at O, the intruder through it ("hold" capture, Definition 5.1)."""
    env = {**TESTBED, **({} if latency is None else {"latency": latency})}
    return GuardiansConfig(n_guardians=1, intruder_speed=intruder_speed, dt=dt, capture="hold",
                           hold_time=2.0, guardian_init={"positions": [[0.0, 0.0]]},
                           intruder_azimuth=1.0, warmup=3.0, arrival_spread=0.0,
                           intruder_distance=3.0, **env)


def critical_speed(dt: float, latency: float | None = None, lo: float = 1.5, hi: float = 4.0,
                   tol: float = 2e-3) -> float:
    """The fastest intruder the project's static guardian (``Static``, pursuit law (5.5)) still
    captures on the testbed, bisected to ``tol`` m/s."""
    from mozzie_baselines.guardians import Static
    from mozzie_eval.common.sweep import play_chunk

    def holds(v_t: float) -> bool:
        frozen, _, _ = play_chunk(testbed_config(v_t, dt, latency), Static(), 0, 1, 0, 1)
        return bool(frozen["captured"][0, 0])

    if not holds(lo) or holds(hi):
        raise RuntimeError(f"the threshold is not bracketed by [{lo}, {hi}] m/s")
    while hi - lo > tol:
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if holds(mid) else (lo, mid)
    return (lo + hi) / 2


def measure_gamma_prime(ctx: Context) -> dict[str, Any]:
    dt = ctx.budget.bisect_dt
    u, rs, rp, tau = (TESTBED[k] for k in ("accel_limit", "rho_s", "rho_p", "latency"))
    analytic, _ = analysis.speed_from_nondimensional(1.0, rp / rs, u, rs, latency=tau)
    sim = critical_speed(dt)
    no_delay = critical_speed(dt, latency=0.0)
    g = float(analysis.gamma(u, rs, rp, sim))
    return {"dt": dt, "v_crit_sim": sim, "v_crit_analytic": float(analytic),
            "gamma_at_sim": g, "gamma_prime_at_sim": float(analysis.gamma_prime(g, u, tau, sim)),
            "v_crit_no_delay": no_delay,
            "gamma_no_delay": float(analysis.gamma(u, rs, rp, no_delay))}


#: A Γ′ at the simulated threshold within this of 1 holds "Γ′ = 0.99 is close to 1".
GAMMA_PRIME_TOL = 0.05


def judge_gamma_prime(data: dict[str, Any]) -> dict[str, Any]:
    gp = data["gamma_prime_at_sim"]
    held = abs(gp - 1.0) <= GAMMA_PRIME_TOL
    measured = (f"v_T,crit {data['v_crit_sim']:.3f} m/s simulated (Γ = {data['gamma_at_sim']:.2f},"
                f" Γ′ = {gp:.3f}) vs {data['v_crit_analytic']:.3f} from Γ′ = 1; without delay "
                f"{data['v_crit_no_delay']:.3f} (Γ = {data['gamma_no_delay']:.2f})")
    return verdict(measured, f"bisection ±0.001 m/s at dt = {data['dt']:g} s", held,
                   f"Γ′ at the simulated threshold is {gp:.3f}, not within "
                   f"{GAMMA_PRIME_TOL} of 1")


# Chapter 5: swarming ----------------------------------------------------------------------
SPEED_KR = (0.1, 0.5, 0.9)


def measure_fig_5_7(ctx: Context) -> dict[str, Any]:
    from mozzie_baselines.guardians import speed_maximising_w as table_w
    from mozzie_eval.figures import swarm_speed as ss

    b = ctx.budget
    out = {}
    for k_r in SPEED_KR:
        speeds = []
        for w in b.speed_w:
            key = _key("speed", k_r, w, b.speed_envs, b.speed_settle, b.speed_measure,
                       ctx.seed, GuardiansConfig().to_dict(),
                       code_version(GUARDIANS_CODE + ("mozzie_eval.figures.swarm_speed",)))
            speeds.append(ctx.cache.get_or_run(key, lambda k=k_r, w=w: ss.mean_swarm_speed(
                k, w, b.speed_envs, b.speed_settle, b.speed_measure, ctx.seed)))
        best = ss.speed_maximising_w(b.speed_w, [s["mean_speed"] for s in speeds])
        out[f"{k_r:g}"] = {"curve": speeds, "best": best, "table_w": table_w(k_r)}
    return out


def judge_fig_5_7(data: dict[str, Any]) -> dict[str, Any]:
    edge = [k for k, v in data.items() if v["best"]["at_edge"]]
    peaks = [v["best"]["speed"] for v in data.values()]
    ok, why = non_decreasing([f"K_r={k}" for k in data], peaks)
    reasons = ([f"maximum at the W grid's edge for K_r = {', '.join(edge)}"] if edge else []) + (
        [] if ok else [f"peak speed {why}"])
    measured = "; ".join(f"K_r={k}: W* = {v['best']['w']:.2f} rad/√s (v̄ {v['best']['speed']:.3f}"
                         f" m/s; baselines use {v['table_w']:.2f})" for k, v in data.items())
    return verdict(measured, None, not reasons, "; ".join(reasons))


FIG_5_9_GAMMA = (0.9, 0.7, 0.5)  # in the order of falling Γ
FIG_5_9_NP = (6, 10, 14)
#: The cells §5.3.5 claims P_cap = 1.0 in: "for Γ greater than 0.7" at N_P = 10 and "for
#: N_P > 10" at Γ = 0.7. Both are strict, and they meet at (Γ = 0.7, N_P = 10): were that cell
#: 1.0 the text would say N_P ≥ 10, so it is the boundary, measured and shown, not claimed.
FIG_5_11_CELLS = ((0.8, 10), (0.9, 10), (0.7, 12), (0.7, 14))
FIG_5_11_BOUNDARY = (0.7, 10)
#: Warm-up (earliest arrival, s) of the Fig. 5.9 / 5.11 cells. Both figures are steady-state
#: results (docs/model.md); the environment's 10 s leaves the crystallised lattice (K_r = 0) still
#: ringing down from the disc start: its mean guardian speed is 0.088 m/s at 10 s, 0.013 at 20 s,
#: 0.002 at 30 s (decay time ≈ 5 s; 100 swarms, N_P = 10). At 10 s velocity alignment (Γ = 0.7,
#: N_P = 10) missed 5 of 4000 intruders, all arriving within 1.6 s of the warm-up, which a longer
#: warm-up (same draws) captures: 4000/4000 at 20 s and at 30 s. Random swarming (K_r = 0.3,
#: Γ = 0.9) gives 0.550 [0.528, 0.572] at 10 s, 0.558 at 20 s, 0.560 [0.538, 0.582] at 50 s
#: (2000 trials each). 20 s rather than 30 s keeps Fig. 5.9's 50 cells affordable (episodes of
#: about 38 s instead of 48 s).
STEADY_WARMUP = 20.0


def _sweep_cell(ctx: Context, strategy: str, k_r: float, gamma: float, n_p: int
                ) -> dict[str, Any]:
    """A cell of :mod:`mozzie_eval.figures.guardians_sweep`: the environment's defaults, in steady
    state
    (warm-up :data:`STEADY_WARMUP`)."""
    from mozzie_eval.figures import guardians_sweep as gs

    config = gs.make_config(strategy, gamma, 0.5, n_p, {"warmup": STEADY_WARMUP})
    return ctx.p_cap(config, gs.make_policy(strategy, k_r))


def _curves(ctx: Context, cells: Sequence[tuple[float, int]]) -> dict[str, Any]:
    kr = ctx.budget.kr
    return {"kr": list(kr), "curves": {f"Γ={g:g} N_P={n}": [
        _sweep_cell(ctx, "random", k, g, n)["p_cap"] for k in kr] for g, n in cells}}


def measure_fig_5_9_kr0(ctx: Context) -> dict[str, Any]:
    return {f"Γ={g:g} N_P=10": _sweep_cell(ctx, "random", 0.0, g, 10)["p_cap"]
            for g in FIG_5_9_GAMMA}


def judge_fig_5_9_kr0(data: dict[str, Any]) -> dict[str, Any]:
    held, why = approx_proportion(data, 0.0)
    return verdict(_joined(data), _intervals(data), held, why)


def measure_fig_5_9a(ctx: Context) -> dict[str, Any]:
    return _curves(ctx, [(g, 10) for g in FIG_5_9_GAMMA])


def measure_fig_5_9b(ctx: Context) -> dict[str, Any]:
    return _curves(ctx, [(0.9, n) for n in FIG_5_9_NP])


#: Parametric-bootstrap resamples behind an optimum's interval, and the share of them in which
#: the optimum must move the claimed way for the motion to count as resolved (one-sided 95 %).
OPTIMUM_DRAWS = 4000
RESOLVED = 0.95


def optimum_location(grid: Sequence[float], estimates: Sequence[float]) -> float:
    """K_r* of a P_cap curve: the vertex of the parabola through the best grid point and its two
    neighbours (kept within them), or the grid point itself at an edge or on a flat top.

    The grid's argmax snaps to 0.1 and on a flat top follows one cell's noise; the three-point
    vertex is the usual sub-grid estimate of a peak's position.
    """
    p = np.asarray(estimates, float)
    i = int(np.argmax(p))
    if i in (0, len(p) - 1):
        return float(grid[i])
    curvature = p[i - 1] - 2 * p[i] + p[i + 1]
    if curvature >= 0:  # three equal values: no peak to interpolate
        return float(grid[i])
    offset = float(np.clip(0.5 * (p[i - 1] - p[i + 1]) / curvature, -1.0, 1.0))
    step = grid[i + 1] - grid[i] if offset > 0 else grid[i] - grid[i - 1]
    return float(grid[i] + offset * step)


def optimum_draws(grid: Sequence[float], props: Sequence[dict[str, Any]], draws: int,
                  rng: np.random.Generator) -> np.ndarray:
    """K_r* of ``draws`` parametric-bootstrap curves (each cell's count redrawn binomially)."""
    n = np.array([p["trials"] for p in props])
    k = rng.binomial(n, np.array([p["successes"] for p in props]) / np.maximum(n, 1),
                     size=(draws, len(props)))
    return np.array([optimum_location(grid, row / np.maximum(n, 1)) for row in k])


def plateau(grid: Sequence[float], props: Sequence[dict[str, Any]]) -> tuple[float, float]:
    """The K_r range whose intervals reach the best cell's interval (flat within intervals)."""
    best = props[int(np.argmax([p["estimate"] for p in props]))]
    near = [k for k, p in zip(grid, props, strict=True) if p["ci"][1] >= best["ci"][0]]
    return min(near), max(near)


def judge_optimum_moves(data: dict[str, Any]) -> dict[str, Any]:
    """Fig. 5.9: on every curve the best P_cap beats K_r = 0 beyond the intervals (randomness
    helps), and the optimum K_r* (:func:`optimum_location`) moves the claimed way along the
    curves' order (falling Γ, or growing N_P): non-decreasing point estimates, and the last
    above the first in at least :data:`RESOLVED` of the bootstrap resamples.

    An optimum at the grid's top is allowed: (5.17) bounds K_r < 1, and §5.3.4 advises K_r ≈ 1
    against fast intruders. The motion must be resolved, not only ordered, because on flat tops
    the point estimates order themselves by chance; an unresolved motion is not held, with the
    optima's intervals and each curve's flat range as the reason.
    """
    kr, curves = data["kr"], data["curves"]
    rng = np.random.default_rng(0)  # the verdict is a function of the cached counts
    names = list(curves)
    best = {n: optimum_location(kr, [p["estimate"] for p in curves[n]]) for n in names}
    boot = {n: optimum_draws(kr, curves[n], OPTIMUM_DRAWS, rng) for n in names}
    ci = {n: np.percentile(boot[n], [2.5, 97.5]) for n in names}
    reasons = []
    for name, props in curves.items():
        top = props[int(np.argmax([p["estimate"] for p in props]))]
        if top["ci"][0] <= props[0]["ci"][1]:
            reasons.append(f"{name}: best P_cap {top['estimate']:.2f} not above K_r = "
                           f"{kr[0]:g} beyond the intervals")
    ok, why = non_decreasing(names, [round(best[n], 3) for n in names])
    share = float(np.mean(boot[names[-1]] > boot[names[0]]))
    if not ok or share < RESOLVED:
        flat = "; ".join("{}: K_r {:g}–{:g}".format(n, *plateau(kr, curves[n])) for n in names)
        reasons.append(
            ("" if ok else f"optimal K_r {why}; ")
            + f"not resolved at {curves[names[0]][0]['trials']} trials per cell: K_r* of "
            f"{names[-1]} is above that of {names[0]} in {share:.0%} of the bootstrap resamples "
            f"(needs {RESOLVED:.0%}); the curves are flat within their intervals over {flat}")
    measured = "; ".join(
        f"{n}: K_r* = {best[n]:.2f} [{ci[n][0]:.2f}, {ci[n][1]:.2f}], P_cap max "
        f"{max(p['estimate'] for p in curves[n]):.2f} (K_r=0: {curves[n][0]['estimate']:.2f})"
        for n in names) + f"; P(K_r* {names[-1]} > {names[0]}) = {share:.2f}"
    return verdict(measured, None, not reasons, "; ".join(reasons))


def measure_fig_5_11(ctx: Context) -> dict[str, Any]:
    claimed = {f"Γ={g:g} N_P={n}": _sweep_cell(ctx, "alignment", 0.0, g, n)["p_cap"]
               for g, n in FIG_5_11_CELLS}
    g, n = FIG_5_11_BOUNDARY
    return {"claimed": claimed,
            "boundary": {f"Γ={g:g} N_P={n}": _sweep_cell(ctx, "alignment", 0.0, g, n)["p_cap"]}}


def judge_fig_5_11(data: dict[str, Any]) -> dict[str, Any]:
    """Exact: every trial of every claimed cell. The text gives no trial count for Fig. 5.11 to
    weigh a rare miss against, and the misses seen at the 10 s warm-up were a swarm not yet in
    steady state (:data:`STEADY_WARMUP`), not a rare failure of the strategy."""
    held, why = exact_proportion(data["claimed"], 1.0)
    boundary = "; ".join(f"{k} (boundary, not claimed): {fmt_prop(p)[0]}"
                         for k, p in data["boundary"].items())
    return verdict(_joined(data["claimed"]) + "; " + boundary, _intervals(data["claimed"]),
                   held, why)


# Chapter 6 --------------------------------------------------------------------------------
GAME_INTRUDERS = ("random", "grouped", "adaptive")


def measure_game(ctx: Context) -> dict[str, Any]:
    from mozzie_eval.figures import payoff_matrix as pm

    episodes = ctx.budget.game_episodes
    if ctx.budget.name == "quick":
        n_p, env = pm.QUICK["n_guardians"], dict(pm.QUICK_ENV)
    else:
        n_p, env = pm.DEFAULTS["n_guardians"], {}
    base = pm.base_config(0.9, 0.5, n_p, 3, pm.PAYOFF_PRESETS[pm.DEFAULT_PRESET]["eta"],
                          math.inf, env)
    cells = {(g, i): (pm.make_config(base, g, i), pm.make_policy(g))
             for g in pm.DEFAULT_GUARDIANS for i in GAME_INTRUDERS}
    chunk = min(episodes, pm.DEFAULTS["chunk"])
    summaries = {}
    for (g, i), (config, policy) in cells.items():
        key = _key("game", config.to_dict(), _policy_id(policy), episodes, ctx.seed, chunk,
                   code_version(GUARDIANS_CODE + ("mozzie_eval.figures.payoff_matrix",)))
        cell = ctx.cache.get_or_run(key, lambda c={(g, i): cells[g, i]}: (
            pm.summarise_cell(pm.run_cells(c, episodes, ctx.seed, chunk, ctx.workers)
                              [next(iter(c))])))
        summaries[g, i] = {**cell, "episode_j_g": np.asarray(cell["episode_j_g"], float)}
    responses = pm.best_responses(summaries, pm.DEFAULT_GUARDIANS, GAME_INTRUDERS)
    gain = {g: pm.mean_interval(np.asarray(summaries[g, "random"]["episode_j_g"])
                                - np.asarray(summaries[g, "grouped"]["episode_j_g"]))
            for g in pm.DEFAULT_GUARDIANS}
    return {"n_guardians": n_p, "episodes": episodes,
            "best_response": {g: r["intruder"] for g, r in responses.items()},
            "grouping_gain": gain}


def judge_game(data: dict[str, Any]) -> dict[str, Any]:
    gain = data["grouping_gain"]
    bad = [g for g, d in gain.items() if not d["mean"] > 0]
    measured = "; ".join(f"{g}: {d['mean']:+.2f} (best response {data['best_response'][g]})"
                         for g, d in gain.items())
    interval = "; ".join(f"{g} [{d['ci'][0]:+.2f}, {d['ci'][1]:+.2f}]" for g, d in gain.items())
    return verdict(measured, interval, not bad,
                   "grouping does not raise J_I against " + ", ".join(bad))


def _joined(props: dict[str, dict[str, Any]]) -> str:
    return "; ".join(f"{k}: {fmt_prop(p)[0]}" for k, p in props.items())


def _intervals(props: dict[str, dict[str, Any]]) -> str:
    return "; ".join(f"{k}: {fmt_prop(p)[1]}" for k, p in props.items())


_P4 = PURSUIT_CODE
_G5 = GUARDIANS_CODE
CLAIMS: tuple[Claim, ...] = (
    Claim("fig4.6-radial", "§4.2.4, Fig. 4.6 (d, f)",
          "In the radial component u_A has the smallest maximum acceleration μ_max and energy E_μ "
          "(against u_B, u_C; ideal, until the first close encounter)",
          _pursuit_metrics("ideal", ("mu_max", "E_mu")),
          _ordering_judge(("mu_max", "E_mu"), TEXT_LAWS), _P4),
    Claim("fig4.6-radial-naive", "§4.2.4, Fig. 4.6 (d, f)",
          "… and also against the naive laws Naive 1 (μ* = 0.4) and Naive 2 (μ* = 0.7) drawn in "
          "the same figure",
          measure_fig_4_6_naive, judge_fig_4_6_naive, _P4),
    Claim("fig4.7-J", "§4.2.4, Fig. 4.7-b",
          "After a near miss (tracking 10 s) u_A has the smallest J = ∫ x1² dt",
          _pursuit_metrics("near_miss", ("J",)), _ordering_judge(("J",), CHAPTER_4_LAWS), _P4),
    Claim("fig4.7-Etot", "§4.2.4, Fig. 4.7-c",
          "After a near miss u_A has the smallest energy consumption E_tot (against u_B, u_C and "
          "the naive laws)",
          measure_fig_4_7_etot, judge_fig_4_7_etot, _P4),
    Claim("table4.2-uA", "§4.3.2, Table 4.2",
          "With the 1 m/s² motor limit and the hovercraft's noise, u_A has the smallest "
          "acceleration (U_max; μ_max against u_B, u_C: the table's naive law has 0.80 against "
          "u_A's 0.81), the smallest energies (E_μ, E_tot) and the longest T_cap, against u_B, "
          "u_C and the table's naive law (μ* = 0.8: its commanded μ_max)",
          measure_table_4_2, judge_table_4_2_ua, _P4),
    Claim("table4.2-naive", "§4.3.2, Table 4.2",
          "The naive law (μ* = 0.8, the table's μ_max) has the shortest capture time and the "
          "largest energy expenditure (in the table E_μ: 0.79; its E_tot 2.38 is not the "
          "largest)",
          measure_table_4_2, judge_table_4_2_naive, _P4),
    Claim("prop5.1", "§5.2.1, Prop. 5.1 (5.1)",
          "Guardians at rest at close encounter never capture when Γ < 1 "
          f"(static ring, N_P = {STATIC_NP})",
          measure_prop_5_1, judge_prop_5_1, _G5 + ("mozzie_eval.figures.capture_regions",)),
    Claim("cor5.1", "§5.2.1, Cor. 5.1 (5.7)",
          "A guardian at rest at close encounter captures every intruder that comes within ρ_p "
          "when Γ > 2/(1 − α)",
          measure_cor_5_1, judge_cor_5_1, _G5 + ("mozzie_eval.figures.capture_regions",)),
    Claim("cor5.2", "§5.2.2, Cor. 5.2 (5.8), App. A.2 (A.8)",
          "Guardians circling O at radius ρ_p, as many as (A.8) asks, capture every intruder "
          "where (5.8) holds",
          measure_cor_5_2, judge_cor_5_2, _G5 + ("mozzie_eval.figures.capture_regions",)),
    Claim("v0-5.6", "§5.2.2, Prop. 5.2 (5.6)",
          "v0 = v_T √(Γ(1 − α)/2); an intruder met with ‖v_T/P‖ ≤ v0 at close encounter is "
          "captured (static, circling and swarming guardians)",
          measure_v0, judge_v0, _G5 + ("mozzie_eval.figures.guardians_sweep",)),
    Claim("fig5.3", "§5.2, Fig. 5.3",
          "The capture regions: R1 (Γ < 1) static never captures, R3 ((5.7)) static always does, "
          "R2 ((5.8)) circling does; ∂1 < ∂2 < ∂3",
          measure_fig_5_3, judge_fig_5_3, _G5 + ("mozzie_eval.figures.capture_regions",)),
    Claim("gamma-prime-5.28", "§5.4.3 (5.28)",
          "With latency τ a static guardian needs Γ′ = Γ − 2ū_Pτ/v_T ≥ 1; on the testbed "
          "(ū_P = 6, ρ_s = 0.6, ρ_p = 0.4, τ = 0.17 s) capture needed v_T < 2.6 m/s, Γ′ = 0.99",
          measure_gamma_prime, judge_gamma_prime, _G5),
    Claim("fig5.7", "§5.3.2, Fig. 5.7",
          "For every K_r an intensity W maximises the mean swarm speed, and K_r raises it",
          measure_fig_5_7, judge_fig_5_7, _G5 + ("mozzie_eval.figures.swarm_speed",)),
    Claim("fig5.9-kr0", "§5.3.3, Fig. 5.9-a",
          "Random swarming: P_cap ≈ 0 at K_r = 0 (crystallised formation) for Γ < 1 "
          "(Γ = 0.5, 0.7, 0.9; N_P = 10)",
          measure_fig_5_9_kr0, judge_fig_5_9_kr0, _G5 + ("mozzie_eval.figures.guardians_sweep",)),
    Claim("fig5.9a-optimum", "§5.3.3, Fig. 5.9-a",
          "P_cap is best at some K_r > 0 (the circled critical points), and the optimal K_r "
          "reduces with increasing Γ (Γ = 0.9, 0.7, 0.5; N_P = 10; steady state)",
          measure_fig_5_9a, judge_optimum_moves, _G5 + ("mozzie_eval.figures.guardians_sweep",)),
    Claim("fig5.9b-optimum", "§5.3.3, Fig. 5.9-b",
          "The optimal K_r increases with N_P (N_P = 6, 10, 14; Γ = 0.9; steady state)",
          measure_fig_5_9b, judge_optimum_moves, _G5 + ("mozzie_eval.figures.guardians_sweep",)),
    Claim("fig5.11", "§5.3.5, Fig. 5.11",
          "Velocity alignment with K_r = 0 always captures (P_cap = 1.0) \"for Γ greater than "
          "0.7\" at N_P = 10 (a), and \"for N_P > 10\" at Γ = 0.7 (b) (steady state)",
          measure_fig_5_11, judge_fig_5_11, _G5 + ("mozzie_eval.figures.guardians_sweep",)),
    Claim("sec6.2.3-grouping", "§6.2.3",
          "Grouping the intruders to arrive together (the naive team strategy) improves the "
          "intruders' payoff: J_G(random) − J_G(grouped) > 0 against every guardian strategy",
          measure_game, judge_game, _G5 + ("mozzie_eval.figures.payoff_matrix",)),
    *fidelity_checks.claims(_G5),
)


def _merge(a: dict[str, Any], b: dict[str, Any]) -> dict[str, Any]:
    """Two verdicts on one claim: held if both are."""
    reason = "; ".join(r for r in (a["reason"], b["reason"]) if r)
    interval = "; ".join(i for i in (a["interval"], b["interval"]) if i) or None
    return verdict(f"{a['measured']}; {b['measured']}", interval, a["held"] and b["held"], reason)


CLAIM_IDS = tuple(c.id for c in CLAIMS)


# ------------------------------------------------------------------------------------- rows
def claim_key(claim: Claim, ctx: Context) -> str:
    """The cache key of a claim's measurement: its code, the budget, the seed, the defaults.

    This module's source is part of it: a measurement also depends on the helpers and constants
    it names (``STEADY_WARMUP``, the cells); the simulations keep their own keys, so after an
    edit here a claim is reassembled from the cached simulations."""
    return _key("claim", claim.id, inspect.getsource(claim.measure),
                dataclasses.asdict(ctx.budget), ctx.seed, GuardiansConfig().to_dict(),
                code_version(claim.code), code_version(("mozzie_eval.figures.fidelity",)))


def evaluate_claim(claim: Claim, ctx: Context) -> dict[str, Any]:
    """The claim's row: id, source, statement, measured value, interval, held, reason."""
    start = time.perf_counter()
    data = ctx.cache.get_or_run(claim_key(claim, ctx), lambda: claim.measure(ctx))
    return {"id": claim.id, "source": claim.source, "statement": claim.statement,
            **claim.judge(data), "seconds": round(time.perf_counter() - start, 2), "data": data}


def _md_cell(text: Any) -> str:
    return "—" if text in (None, "") else str(text).replace("|", "\\|").replace("\n", " ")


def markdown_table(rows: Sequence[dict[str, Any]]) -> str:
    """The rows as a Markdown table (claim, source, statement, project, interval, verdict)."""
    lines = ["| claim | source | dissertation | project | 95 % interval | verdict |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        word = "held" if r["held"] else f"**not held**: {r['reason']}"
        lines.append("| " + " | ".join(_md_cell(x) for x in (
            r["id"], r["source"], r["statement"], r["measured"], r["interval"], word)) + " |")
    return "\n".join(lines)


def markdown_report(report: dict[str, Any]) -> str:
    """``fidelity.md``: the budget, the table, the held count."""
    b = report["budget"]
    held = sum(r["held"] for r in report["rows"])
    return (f"# Fidelity to the dissertation (Chapters 4–6)\n\n"
            f"Budget `{b['name']}`: {b['trials']} trials per P_cap cell "
            f"({b['map_trials']} per capture-map point), Chapter 4 at dt = {b['pursuit_dt']:g} s "
            f"({b['pursuit_seeds']} noisy seeds), {b['game_episodes']} episodes per game cell; "
            f"seed {report['seed']}; mozzie {report['version']}.\n\n"
            f"{held} of {len(report['rows'])} claims held.\n\n"
            + markdown_table(report["rows"]) + "\n")


# ------------------------------------------------------------------------------------- main
def parse_args(argv: Sequence[str] | None) -> argparse.Namespace:
    """Command-line options (see the module docstring)."""
    p = argparse.ArgumentParser(prog="mozzie-fidelity", description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=Path("results"))
    p.add_argument("--quick", action="store_true", help="small trials: a fast check only")
    p.add_argument("--only", nargs="+", metavar="CLAIM", choices=CLAIM_IDS, default=None)
    p.add_argument("--trials", type=int, default=None,
                   help="trials per P_cap cell, map point and game cell (overrides the budget)")
    p.add_argument("--workers", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--list", action="store_true", help="print the claim ids and exit")
    args = p.parse_args(argv)
    if args.trials is not None and args.trials < 1:
        p.error("--trials must be >= 1")
    return args


def budget_of(args: argparse.Namespace) -> Budget:
    """The budget chosen by ``--quick`` and ``--trials``."""
    budget = BUDGETS["quick" if args.quick else "default"]
    if args.trials is not None:
        budget = dataclasses.replace(budget, trials=args.trials, map_trials=args.trials,
                                     game_episodes=args.trials)
    return budget


def main(argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Measure the claims (cached), print and write the table; returns the report."""
    args = parse_args(argv)
    if args.list:
        for c in CLAIMS:
            print(f"{c.id:22s} {c.source}")
        return {"claims": list(CLAIM_IDS)}
    out = args.out / "fidelity"
    remove_stale_temps(out)
    ctx = Context(budget_of(args), args.seed, args.workers, Cache(out / "cache.json"))
    rows = []
    for claim in CLAIMS:
        if args.only and claim.id not in args.only:
            continue
        row = evaluate_claim(claim, ctx)
        rows.append(row)
        print(f"{row['id']:22s} {'held' if row['held'] else 'NOT HELD':8s} "
              f"{row['measured']}  ({row['seconds']:.1f} s)"
              + ("" if row["held"] else f"\n{'':31s}{row['reason']}"), flush=True)
    report = {"script": "mozzie_eval.figures.fidelity", "version": mozzie_envs.__version__,
              "budget": dataclasses.asdict(ctx.budget), "seed": args.seed, "rows": rows,
              "cache": {"computed": ctx.cache.computed, "reused": ctx.cache.reused}}
    paths = [write_json_atomic(out / "fidelity.json", report),
             write_text_atomic(out / "fidelity.md", markdown_report(report))]
    print(f"{sum(r['held'] for r in rows)}/{len(rows)} held; wrote "
          + ", ".join(str(p) for p in paths), file=sys.stderr)
    return report


if __name__ == "__main__":
    from mozzie_eval.cli import run as run_cli

    raise SystemExit(run_cli(main))
